// The aggregate table: every configuration, population and metric, with the
// same units and resampling as the claims (README: "Statistics").
#include <cmath>
#include <nlohmann/json.hpp>

#include "cells.h"

namespace claims {

namespace {

// Mean and IQM (and the mean t* of the same episodes) with their intervals.
Figure figure_of(const detail::Cells& cells, const detail::Cells* t_star, const Settings& s, common::Rng rng) {
  Figure f;
  f.operand = cells.configuration;
  f.seeds = cells.seeds.size();
  f.episodes = cells.episodes.size();
  f.episodes_before_where = cells.episodes_before_where;
  std::vector<double> mean, iqm, star;
  detail::Resampler r(rng);
  for (int i = 0; i < s.resamples; ++i) {
    r.next();
    const detail::Sample x = detail::sample({&cells}, &r);
    mean.push_back(aggregate(x.values, Aggregate::mean));
    iqm.push_back(aggregate(x.values, Aggregate::iqm));
    if (t_star) star.push_back(aggregate(detail::sample({t_star}, &r).values, Aggregate::mean));
  }
  auto interval = [&](std::vector<double>& reps, const Strata& data, Aggregate how) {
    std::sort(reps.begin(), reps.end());
    const double tail = 0.5 * (1.0 - s.confidence);
    return Interval{aggregate(data, how), quantile(reps, tail), quantile(reps, 1.0 - tail)};
  };
  f.mean = interval(mean, cells.values, Aggregate::mean);
  f.iqm = interval(iqm, cells.values, Aggregate::iqm);
  if (t_star) f.t_star = interval(star, t_star->values, Aggregate::mean);
  return f;
}

}  // namespace

std::vector<AggregateRow> aggregate_table(const Table& table, const Settings& s) {
  std::vector<AggregateRow> rows;
  for (const Configuration& c : table.configurations) {
    for (const auto& [name, episodes] : {std::pair{"random", Episodes::random}, {"scenario", Episodes::scenario}}) {
      Population p;
      p.episodes = episodes;
      for (const std::string& metric : metric_names()) {
        const Metric m{metric, std::nullopt};
        detail::Cells cells = detail::cells_of(c, m, p, false);
        if (cells.empty()) continue;
        const bool by_episode = cells.seeds.size() < 2;
        if (by_episode) cells = detail::cells_of(c, m, p, true);
        std::optional<detail::Cells> t_star;
        if (metric == "f_t_star_m") t_star = detail::cells_of(c, {"t_star", std::nullopt}, p, by_episode);
        const std::string key = c.name + "/" + name + "/" + metric;
        AggregateRow row{c.name, name, by_episode ? "episode" : "seed", {}};
        row.figure = figure_of(cells, t_star ? &*t_star : nullptr, s, common::Rng(s.seed, "claims-aggregate/" + key));
        row.figure.metric = metric;
        rows.push_back(std::move(row));
      }
    }
  }
  return rows;
}

std::string aggregates_json(const Settings& s, const std::vector<AggregateRow>& rows) {
  using nlohmann::json;
  auto num = [](double v) { return std::isfinite(v) ? json(v) : json(nullptr); };
  auto interval = [&](const Interval& i) { return json{{"point", num(i.point)}, {"ci", {num(i.lo), num(i.hi)}}}; };
  json out = json::array();
  for (const AggregateRow& r : rows) {
    const Figure& f = r.figure;
    out.push_back({{"config", r.configuration},
                   {"population", r.population},
                   {"metric", f.metric},
                   {"unit", r.unit},
                   {"seeds", f.seeds},
                   {"episodes", f.episodes},
                   {"mean", interval(f.mean)},
                   {"iqm", interval(f.iqm)},
                   {"t_star", f.t_star ? interval(*f.t_star) : json(nullptr)}});
  }
  const json statistics = {{"resamples", s.resamples}, {"confidence", s.confidence}, {"seed", s.seed}};
  return json{{"statistics", statistics}, {"rows", out}}.dump(1) + "\n";
}

}  // namespace claims
