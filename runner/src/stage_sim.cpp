// The `sim` stage: episodes of one scene and human mode, with the scripted
// controller or (sim.controller = "td3") the datactl job's policy.
#include "datactl.h"
#include "sim.h"

namespace runner {

void run_sim_stage(StageContext& ctx) {
  const SimSpec spec = sim_spec_from_params(ctx.job.params, ctx.manifest_dir);
  const nlohmann::json job = {{"stage", ctx.job.stage}, {"name", ctx.job.name}, {"key", ctx.job.key},
                              {"params", ctx.job.params}};
  if (spec.controller == "td3") {
    const TrainedDatactl datactl = load_datactl(ctx.input_of("datactl"), ctx.manifest_dir);
    simulate(spec, ctx.out_dir, job, &ctx.progress, stdout, datactl_controller(*datactl.agent, datactl.spec));
  } else {
    simulate(spec, ctx.out_dir, job, &ctx.progress, stdout);
  }
}

}  // namespace runner
