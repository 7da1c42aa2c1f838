// The `sim` stage: scripted-controller episodes of one scene and human mode.
#include "sim.h"

namespace runner {

void run_sim_stage(StageContext& ctx) {
  const SimSpec spec = sim_spec_from_params(ctx.job.params, ctx.manifest_dir);
  const nlohmann::json job = {{"stage", ctx.job.stage}, {"name", ctx.job.name}, {"key", ctx.job.key},
                              {"params", ctx.job.params}};
  simulate(spec, ctx.out_dir, job, &ctx.progress, stdout);
}

}  // namespace runner
