// The stage table: every stage kind the pipeline offers the engine, with its
// code version (part of every job key: bump it when the stage's output
// changes). Adding a stage adds a line here (runner/README.md, "How to add a stage").
#include "pipeline/pipeline.h"
#include "plan.h"

namespace runner {

// Each stage's run function and planner live in its stages/*.cpp.
void run_datactl_stage(StageContext& ctx);
void run_sim_stage(StageContext& ctx);
void run_vae_stage(StageContext& ctx);
void run_predictor_stage(StageContext& ctx);
void run_demos_stage(StageContext& ctx);
void run_train_stage(StageContext& ctx);
void run_eval_stage(StageContext& ctx);
void run_analysis_stage(StageContext& ctx);
void run_tune_synthetic_stage(StageContext& ctx);  // in tune.cpp, planned by tune itself
void plan_datactl(Planner& p, double fov_deg);
void plan_sim(Planner& p, double fov_deg);
void plan_vae(Planner& p, double fov_deg);
void plan_predictor(Planner& p, double fov_deg);
void plan_demos(Planner& p);
void plan_train(Planner& p);
void plan_eval(Planner& p);
void plan_analysis(Planner& p);

const std::vector<PipelineStage>& pipeline_stages() {
  static const std::vector<PipelineStage> stages = {
      {{"datactl", 1, "the obstacle-avoidance data controller: plain TD3 on depth-bin minima and the goal, for sim jobs",
        &run_datactl_stage},
       &plan_datactl, nullptr},
      {{"sim", 1, "simulation episodes with the scripted (or datactl) controller: MCAP log, episode table, depth frames",
        &run_sim_stage},
       &plan_sim, nullptr},
      {{"vae", 1, "the beta-VAE trained on the depth frames of its input jobs", &run_vae_stage}, &plan_vae, nullptr},
      {{"predictor", 1, "the LSTM predictor of the next human pose and latent, trained on the encoded sim datasets",
        &run_predictor_stage},
       &plan_predictor, nullptr},
      {{"demos", 1, "the demonstration buffer: demonstrations replayed through the perception pipeline",
        &run_demos_stage},
       nullptr, &plan_demos},
      {{"train", 1, "a navigation controller trained with TD3 (+BC) on VAE states", &run_train_stage}, nullptr,
       &plan_train},
      {{"eval", 1, "episodes of a trained controller with a fixed policy", &run_eval_stage}, nullptr, &plan_eval},
      {{"analysis", 6,
        "rates per training seed, the deviation-aware Fréchet metric, social metrics, trajectories, the claims file "
        "decided across seeds and the aggregate table",
        &run_analysis_stage},
       nullptr, &plan_analysis},
      {{"tune_synthetic", 1,
        "test objective of runner tune (tune.synthetic): a known function of the tuned keys, written as the analysis "
        "stage's rates.json and frechet.json",
        &run_tune_synthetic_stage},
       nullptr, nullptr},
  };
  return stages;
}

const StageTable& stage_table() {
  static const StageTable kinds = [] {
    StageTable k;
    for (const PipelineStage& s : pipeline_stages()) k.push_back(s.kind);
    return k;
  }();
  return kinds;
}

Manifest load_manifest(const std::filesystem::path& file, const std::vector<std::string>& overrides) {
  return Manifest::load(file, manifest_schema(), overrides, missing_scenes);
}

}  // namespace runner
