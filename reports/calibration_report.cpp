#include "reports/calibration_report.h"

#include <cmath>
#include <nlohmann/json.hpp>

namespace tvac::reports {
namespace {

std::string sig(double v) {
  if (!std::isfinite(v)) return "-";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.4g", v);
  return buf;
}

std::string joined(const std::vector<std::string>& v) {
  std::string out;
  for (const auto& s : v) out += (out.empty() ? "" : ", ") + s;
  return out.empty() ? "-" : out;
}

const Colour kNodeColours[] = {Colour::kRed,    Colour::kOrange, Colour::kBlue, Colour::kGreen,
                               Colour::kPurple, Colour::kTeal,   Colour::kGrey, Colour::kBlack};

nlohmann::ordered_json number(double v) {
  return std::isfinite(v) ? nlohmann::ordered_json(v) : nlohmann::ordered_json();
}

nlohmann::ordered_json optional(const std::optional<double>& v) {
  return v ? number(*v) : nlohmann::ordered_json();
}

}  // namespace

Document calibrationDocument(const CalibrationReport& r) {
  Document d;
  d.title = "Calibration report: " + r.prior_model + " fitted to " + joined(r.runs);
  d.footer = "calibration · " + r.created_utc;
  d.creator = r.software_version;
  d.blocks.push_back(Heading{d.title, 1});
  d.blocks.push_back(Banner{r.accepted     ? "ACCEPTED"
                            : r.prior_kept ? "PRIOR KEPT"
                                           : "REFUSED",
                            r.verdict_detail,
                            r.accepted     ? Mark::kPass
                            : r.prior_kept ? Mark::kIncomplete
                                           : Mark::kFail});
  KeyValues kv;
  kv.items = {{"Created (UTC)", r.created_utc},
              {"Software", r.software_version},
              {"Prior", r.prior_model},
              {"Fitted on", joined(r.runs)},
              {"Held out", joined(r.holdout)}};
  for (const auto& f : r.facts) kv.items.push_back(f);
  if (!r.files.empty()) kv.items.push_back({"Written", joined(r.files)});
  d.blocks.push_back(kv);

  d.blocks.push_back(Heading{"Parameters", 2});
  Table params;
  params.header = {"parameter", "prior", "prior sd", "fitted", "sd", "note"};
  params.numeric = {false, true, true, true, true, false};
  params.caption =
      "A maximum a posteriori fit: the prior is the start model; a parameter at a bound or with "
      "an sd larger than its value is one these runs do not pin.";
  for (const auto& p : r.parameters) {
    params.rows.push_back(
        {{p.name},
         {sig(p.prior)},
         {sig(p.prior_sd)},
         {sig(p.value)},
         {sig(p.sd)},
         {p.flag.empty() ? "" : p.flag, p.flag.empty() ? Mark::kNone : Mark::kFail}});
  }
  d.blocks.push_back(params);

  d.blocks.push_back(Heading{"Nodes: fit and held-out prediction", 2});
  Table nodes;
  nodes.header = {"node", "fit RMSE (K)", "held out, prior (K)", "held out, fitted (K)"};
  nodes.numeric = {false, true, true, true};
  nodes.caption =
      "Simulation RMSE: the model driven by the recorded heater and reference T4 from each run's "
      "first reading. A held-out node predicted worse than by the prior (by more than 1 %) "
      "refuses the calibration.";
  for (const auto& n : r.nodes) {
    const bool worse = n.worseThanPrior();
    nodes.rows.push_back({{n.name},
                          {formatNumber(n.fit_rmse_c, 3)},
                          {n.prior_holdout_rmse_c ? formatNumber(*n.prior_holdout_rmse_c, 3) : "-"},
                          {n.holdout_rmse_c ? formatNumber(*n.holdout_rmse_c, 3) : "-",
                           !n.holdout_rmse_c ? Mark::kNone
                           : worse           ? Mark::kFail
                                             : Mark::kPass}});
  }
  d.blocks.push_back(nodes);

  for (const auto& run : r.residuals) {
    TimePlot plot;
    plot.title = "Residuals, " + run.run + ": reading - simulation";
    plot.left_label = "K";
    plot.zero_line = true;
    double t0 = 0.0, t1 = 1.0;
    bool any = false;
    for (std::size_t i = 0; i < run.traces.size(); ++i) {
      const auto& tr = run.traces[i];
      if (!tr.t.empty()) {
        t0 = any ? std::min(t0, tr.t.front()) : tr.t.front();
        t1 = any ? std::max(t1, tr.t.back()) : tr.t.back();
        any = true;
      }
      plot.series.push_back({run.nodes[i], &tr, kNodeColours[i % 8]});
    }
    plot.t0_s = t0;
    plot.t1_s = t1 > t0 ? t1 : t0 + 1.0;
    d.blocks.push_back(plot);
  }

  if (!r.settings.empty() || !r.suite.empty()) {
    d.blocks.push_back(Heading{"The filter, tuned on the scenario suite", 2});
    if (!r.suite_payloads.empty())
      d.blocks.push_back(Paragraph{"Payloads " + r.suite_payloads + "."});
    Table settings;
    settings.header = {"setting", "start", "tuned"};
    settings.numeric = {false, true, true};
    for (const auto& s : r.settings)
      settings.rows.push_back({{s.name}, {sig(s.start)}, {sig(s.tuned)}});
    if (!settings.rows.empty()) d.blocks.push_back(settings);
    Table suite;
    suite.header = {"scenario", "before (K)", "after (K)"};
    suite.numeric = {false, true, true};
    suite.caption =
        "RMSE after settling, e = T4_ref - estimate, mean over the suite's payloads; a scenario "
        "worse by more than 0.3 K refuses the tune.";
    for (const auto& s : r.suite) {
      suite.rows.push_back(
          {{s.scenario},
           {formatNumber(s.before_c, 2)},
           {formatNumber(s.after_c, 2), s.after_c > s.before_c + 0.3 ? Mark::kFail : Mark::kPass}});
    }
    if (!suite.rows.empty()) d.blocks.push_back(suite);
  }
  return d;
}

std::string toJson(const CalibrationReport& r) {
  using nlohmann::ordered_json;
  ordered_json j = {{"schema", "tvac-calibration/1"},
                    {"created_utc", r.created_utc},
                    {"software", r.software_version},
                    {"prior_model", r.prior_model},
                    {"runs", r.runs},
                    {"holdout", r.holdout},
                    {"accepted", r.accepted},
                    {"prior_kept", r.prior_kept},
                    {"verdict", r.verdict_detail},
                    {"files", r.files}};
  ordered_json facts = ordered_json::object();
  for (const auto& [k, v] : r.facts) facts[k] = v;
  j["facts"] = facts;
  ordered_json params = ordered_json::array();
  for (const auto& p : r.parameters) {
    params.push_back({{"name", p.name},
                      {"prior", number(p.prior)},
                      {"prior_sd", number(p.prior_sd)},
                      {"value", number(p.value)},
                      {"sd", number(p.sd)},
                      {"flag", p.flag}});
  }
  j["parameters"] = params;
  ordered_json nodes = ordered_json::array();
  for (const auto& n : r.nodes) {
    nodes.push_back({{"name", n.name},
                     {"fit_rmse_c", number(n.fit_rmse_c)},
                     {"prior_holdout_rmse_c", optional(n.prior_holdout_rmse_c)},
                     {"holdout_rmse_c", optional(n.holdout_rmse_c)}});
  }
  j["nodes"] = nodes;
  ordered_json settings = ordered_json::array();
  for (const auto& s : r.settings)
    settings.push_back({{"name", s.name}, {"start", number(s.start)}, {"tuned", number(s.tuned)}});
  j["settings"] = settings;
  ordered_json suite = ordered_json::array();
  for (const auto& s : r.suite) {
    suite.push_back({{"scenario", s.scenario},
                     {"before_c", number(s.before_c)},
                     {"after_c", number(s.after_c)}});
  }
  j["suite"] = {{"payloads", r.suite_payloads}, {"scenarios", suite}};
  return j.dump(2) + "\n";
}

}  // namespace tvac::reports
