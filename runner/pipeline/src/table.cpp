// The stage table: every stage kind the pipeline offers the engine, with its
// code version (part of every job key: bump it when the stage's output
// changes), its manifest keys and its planner; and the key table they make.
// Adding a stage adds a line here (runner/README.md, "How to add a stage").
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
void run_personas_stage(StageContext& ctx);
void run_tune_synthetic_stage(StageContext& ctx);  // in tune.cpp, planned by tune itself
void plan_datactl(Planner& p, const DataSource& source);
void plan_sim(Planner& p, const DataSource& source);
void plan_vae(Planner& p, const DataSource& source);
void plan_predictor(Planner& p, const DataSource& source);
void plan_demos(Planner& p);
void plan_train(Planner& p);
void plan_eval(Planner& p);
void plan_analysis(Planner& p);
void plan_personas(Planner& p);

const std::vector<PipelineStage>& pipeline_stages() {
  static const std::vector<PipelineStage> stages = {
      {{"datactl", 2, "the obstacle-avoidance data controller: plain TD3 on depth-bin minima and the goal, for sim jobs",
        &run_datactl_stage},
       &datactl_keys, &plan_datactl, nullptr},
      {{"sim", 1, "simulation episodes with the scripted (or datactl) controller: MCAP log, episode table, depth frames",
        &run_sim_stage},
       &sim_keys, &plan_sim, nullptr},
      {{"vae", 2, "the beta-VAE trained on the depth frames of its input jobs", &run_vae_stage}, &vae_keys, &plan_vae, nullptr},
      {{"predictor", 1, "the LSTM predictor of the next human pose and latent, trained on the encoded sim datasets",
        &run_predictor_stage},
       &predictor_keys, &plan_predictor, nullptr},
      {{"demos", 1, "the demonstration buffer: demonstrations replayed through the perception pipeline",
        &run_demos_stage},
       &demos_keys, nullptr, &plan_demos},
      {{"train", 2, "a navigation controller trained with TD3 (+BC) on VAE states", &run_train_stage}, &train_keys,
       nullptr, &plan_train},
      {{"eval", 1, "episodes of a trained controller with a fixed policy", &run_eval_stage}, &eval_keys, nullptr, &plan_eval},
      {{"analysis", 6,
        "rates per training seed, the deviation-aware Fréchet metric, social metrics, trajectories, the claims file "
        "decided across seeds and the aggregate table",
        &run_analysis_stage},
       &analysis_keys, nullptr, &plan_analysis},
      {{"personas", 1,
        "the persona cross-evaluation: every row controller's scenario episodes against every column persona's "
        "demonstrations (passing side, closest approach, f(t*), F), with intervals across seeds and its claims file",
        &run_personas_stage},
       &personas_keys, nullptr, &plan_personas},
      {{"tune_synthetic", 1,
        "test objective of runner tune (tune.synthetic): a known function of the tuned keys, written as the analysis "
        "stage's rates.json and frechet.json",
        &run_tune_synthetic_stage},
       nullptr, nullptr, nullptr},
  };
  return stages;
}

// The general keys (run, scenes, controllers, reward), then each stage's in
// planning order, then runner tune's: the order of the README's key table.
const Schema& manifest_schema() {
  static const Schema schema = [] {
    Schema s;
    general_keys(s);
    for (const PipelineStage& stage : pipeline_stages()) {
      if (stage.keys) stage.keys(s);
    }
    tune_keys(s);
    report_keys(s);
    return s;
  }();
  return schema;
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
