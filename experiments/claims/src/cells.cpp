#include "cells.h"

#include <algorithm>

namespace claims::detail {

namespace {

bool in_population(const Episode& e, const Population& p) {
  if (p.episodes == Episodes::random && !e.scenario.empty()) return false;
  if (p.episodes == Episodes::scenario && e.scenario.empty()) return false;
  if (!p.human_modes.empty() &&
      std::find(p.human_modes.begin(), p.human_modes.end(), e.human_mode) == p.human_modes.end()) {
    return false;
  }
  return p.scenarios.empty() || std::find(p.scenarios.begin(), p.scenarios.end(), e.scenario) != p.scenarios.end();
}

const double* value_of(const Episode& e, const std::string& metric) {
  auto it = e.values.find(metric);
  return it == e.values.end() ? nullptr : &it->second;
}

}  // namespace

Cells cells_of(const Configuration& c, const Metric& m, const Population& p, bool by_episode) {
  struct Sum {
    double sum = 0.0;
    size_t n = 0;
  };
  std::map<std::string, std::map<std::string, Sum>> by_stratum;
  Cells out;
  out.configuration = c.name;
  out.by_episode = by_episode;
  for (const Run& run : c.runs) {
    for (size_t i = 0; i < run.episodes.size(); ++i) {
      const Episode& e = run.episodes[i];
      const double* v = value_of(e, m.name);
      if (v == nullptr || !in_population(e, p)) continue;
      ++out.episodes_before_where;
      if (p.where) {
        const double* w = value_of(e, p.where->metric);
        if (w == nullptr || !p.where->holds(*w)) continue;
      }
      const std::string episode = run.seed + "/" + std::to_string(i);
      Sum& s = by_stratum[e.stratum][by_episode ? episode : run.seed];
      s.sum += m.indicator ? double(m.indicator->holds(*v)) : *v;
      ++s.n;
      out.seeds.insert(run.seed);
      out.episodes.insert(episode);
    }
  }
  for (const auto& [stratum, units] : by_stratum) {
    out.strata.push_back(stratum);
    out.ids.emplace_back();
    out.values.emplace_back();
    for (const auto& [id, s] : units) {
      out.ids.back().push_back(id);
      out.values.back().push_back(s.sum / double(s.n));
    }
  }
  return out;
}

std::vector<size_t> Resampler::indices(const Cells& c, size_t stratum) {
  if (c.by_episode) return draw(c.configuration + '\x1f' + c.strata[stratum], c.ids[stratum]);
  const std::vector<std::string> seeds(c.seeds.begin(), c.seeds.end());
  std::vector<size_t> out;
  for (size_t s : draw(c.configuration, seeds)) {
    const auto& ids = c.ids[stratum];
    const auto it = std::find(ids.begin(), ids.end(), seeds[s]);
    if (it != ids.end()) out.push_back(size_t(it - ids.begin()));
  }
  return out;
}

const std::vector<size_t>& Resampler::draw(std::string key, const std::vector<std::string>& units) {
  for (const auto& id : units) key += '\x1f' + id;
  auto [it, fresh] = draws_.try_emplace(key);
  if (fresh) {
    it->second.resize(units.size());
    for (size_t& i : it->second) i = size_t(rng_.below(units.size()));
  }
  return it->second;
}

Sample sample(const std::vector<const Cells*>& parts, Resampler* r) {
  Sample s;
  for (const Cells* c : parts) {
    for (size_t k = 0; k < c->strata.size(); ++k) {
      s.strata.push_back(parts.size() == 1 ? c->strata[k] : c->configuration + "|" + c->strata[k]);
      if (r == nullptr) {
        s.values.push_back(c->values[k]);
        continue;
      }
      s.values.emplace_back();
      for (size_t i : r->indices(*c, k)) s.values.back().push_back(c->values[k][i]);
    }
  }
  return s;
}

}  // namespace claims::detail
