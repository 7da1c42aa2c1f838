// Small synthetic tables for the claims tests.
#pragma once

#include <string>
#include <vector>

#include "claims/claims.h"

namespace claims_test {

// seeds[s][k] = the values of `metric` of seed s's episodes in stratum "sK".
// Random-mode episodes (human mode 1) unless `scenario`, then the stratum is
// the scenario's name.
inline claims::Configuration config(const std::string& name, const std::vector<std::vector<std::vector<double>>>& seeds,
                                    const std::string& metric = "success", bool scenario = false) {
  claims::Configuration c{name, name.find('/') != std::string::npos, {}};
  for (size_t s = 0; s < seeds.size(); ++s) {
    claims::Run run{std::string("seed").append(std::to_string(s)), {}};
    for (size_t k = 0; k < seeds[s].size(); ++k) {
      for (double v : seeds[s][k]) {
        claims::Episode e;
        e.stratum = std::string("s").append(std::to_string(k));
        e.human_mode = scenario ? 5 : 1;
        e.scenario = scenario ? e.stratum : "";
        e.values[metric] = v;
        run.episodes.push_back(e);
      }
    }
    c.runs.push_back(run);
  }
  return c;
}

// Five seeds, two strata, two episodes each, all close to `level` (spread 0.02).
inline claims::Configuration near(const std::string& name, double level, const std::string& metric = "success") {
  std::vector<std::vector<std::vector<double>>> seeds;
  const double offsets[] = {-0.01, 0.0, 0.01, -0.005, 0.005};
  for (double o : offsets) {
    seeds.push_back({{level + o, level + o}, {level + o, level + o}});
  }
  return config(name, seeds, metric);
}

// A claims file holding one claim with the given comparison lines.
inline claims::ClaimsFile one_claim(const std::string& body, const std::string& statistics = "resamples = 2000") {
  return claims::parse_claims(
      std::string("[statistics]\n").append(statistics) + "\n[[claim]]\nid = \"c\"\ntext = \"t\"\npaper = \"p\"\n" + body, "test.toml");
}

}  // namespace claims_test
