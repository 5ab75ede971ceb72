// Nothing unchecked reaches the chamber: a table of malformed inputs, each given to tvac-bench as
// a user would (campaigns run with --simulate, profiles, models, logs, records, options). Each
// must be refused with the documented exit code (2 a bad option value, 3 a bad file), a message
// naming the file, line and the field that is wrong (never a neighbour's), and before any
// simulator or pseudo-terminal was started.

#include <gtest/gtest.h>
#include <sqlite3.h>
#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <string>
#include <vector>

#include "common/run_command.h"

namespace {

namespace fs = std::filesystem;

// Each test process writes only its own case's files (and the few several share), in a folder
// of its own (ctest runs the cases in parallel processes), and removes it when it ends.
std::string dir() {
  static const std::string d = [] {
    const auto p = fs::path(testing::TempDir()) / ("malformed-" + std::to_string(::getpid()));
    return p.string();
  }();
  return d;
}

// The table is built twice in each test process: once when the tests are listed (nothing is
// written), and once to run case g_target (its own files, and those several cases share).
bool g_writing = false;
std::size_t g_building = 0;  // the index of the case whose arguments are being built
std::size_t g_target = static_cast<std::size_t>(-1);
bool g_shared = false;
bool shouldWrite() { return g_writing && (g_shared || g_building == g_target); }
struct Shared {
  Shared() { g_shared = true; }
  ~Shared() { g_shared = false; }
};

std::string write(const std::string& name, const std::string& text) {
  const auto path = (fs::path(dir()) / name).string();
  if (shouldWrite()) std::ofstream(path, std::ios::binary) << text;
  return path;
}

std::string readFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

struct Case {
  std::string name;                    ///< also the test's name
  std::string command;                 ///< tvac-bench's arguments
  int code;                            ///< the exit code it must give
  std::vector<std::string> fragments;  ///< what the message must say
};

// ---- the valid pieces the cases break one at a time ----

std::string instruments(const std::map<std::string, std::string>& extra = {}) {
  std::string text;
  for (const auto& [role, driver] :
       std::vector<std::pair<std::string, std::string>>{{"chamber", "watlow-f4t"},
                                                        {"gauge", "pfeiffer-tpg"},
                                                        {"reference", "fluke-1529"},
                                                        {"payload", "tvac-payload"}}) {
    text += "[instruments." + role + "]\ndriver = \"" + driver + "\"\nconnection = \"/tmp/unused/" +
            role + "\"\n";
    if (auto it = extra.find(role); it != extra.end()) text += it->second + "\n";
  }
  return text;
}

/// A campaign whose only fault is in `extra` (or in the instruments' extra lines).
std::string campaign(const std::string& name, const std::string& extra,
                     const std::map<std::string, std::string>& inst = {},
                     const std::string& profile = "builtin:test1") {
  const std::string text = "[campaign]\nname = \"" + name + "\"\nresults = \"" + name + ".db\"\n" +
                           instruments(inst) + "[[test]]\nprofile = \"" + profile + "\"\n" + extra;
  return write(name + ".toml", text);
}

std::string model(const std::string& replace_from = "", const std::string& replace_to = "") {
  std::string text = readFile(std::string(TVAC_SOURCE_DIR) + "/estimator/models/table3.toml");
  if (!replace_from.empty()) {
    const auto at = text.find(replace_from);
    if (at == std::string::npos) throw std::logic_error("model: no " + replace_from);
    text.replace(at, replace_from.size(), replace_to);
  }
  return text;
}

const std::string kProfile = R"(format = "tvac-profile/1"
[profile]
name = "broken"
start_temperature_c = 20.0
start_pressure_kpa = 100.0
[chamber]
max_temperature_rate_c_per_min = 60
[[segment]]
type = "ramp"
temperature_c = 0.0
pressure_kpa = 60.0
duration_s = 120
[[segment]]
type = "guaranteed_soak"
band_c = 2.0
duration_s = 60
[[disturbance]]
type = "heat_load"
node = "mainboard"
start_s = 30
duration_s = 20
power_w = 0.5
)";

std::string profileWith(const std::string& key_line_from, const std::string& to) {
  std::string text = kProfile;
  const auto at = text.find(key_line_from);
  if (at == std::string::npos) throw std::logic_error("profile: no " + key_line_from);
  text.replace(at, key_line_from.size(), to);
  return text;
}

// Bad numbers and what the message says of each.
const std::vector<std::pair<std::string, std::string>> kBadNumbers = {
    {"nan", "must be a finite number, got nan"},
    {"inf", "must be a finite number, got inf"},
    {"-inf", "must be a finite number, got -inf"},
    {"1e300", "is 1e+300"},
    {"-1e300", "is -1e+300"},
    {"\"12\"", "must be a number, got a string"},
    {"true", "must be a number, got a boolean"},
};

std::string slug(std::string s) {
  for (char& c : s) {
    if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
  }
  return s;
}

std::string sim(const std::string& path) { return "run --simulate --no-report " + path; }

std::vector<Case> cases() {
  std::vector<Case> out;
  g_building = 0;
  auto add = [&](std::string name, std::string command, int code,
                 std::vector<std::string> fragments) {
    out.push_back({slug(name), std::move(command), code, std::move(fragments)});
    g_building = out.size();
  };

  // 1. Every number of a campaign, each bad number in turn: exit 3, naming the field.
  struct Field {
    std::string table, key, path;  // table text before the key; its dotted path
  };
  const std::vector<Field> fields = {
      {"[run]\n", "tick_s", "run.tick_s"},
      {"[run]\n", "payload_period_s", "run.payload_period_s"},
      {"[run]\n", "settle_s", "run.settle_s"},
      {"[run]\n", "ride_out_s", "run.ride_out_s"},
      {"[safe_state]\n", "temperature_c", "safe_state.temperature_c"},
      {"[safe_state]\n", "pressure_kpa", "safe_state.pressure_kpa"},
      {"[estimator]\n", "gain_w_per_k_s", "estimator.gain_w_per_k_s"},
      {"[estimator]\nname = \"kalman\"\n", "node_noise_k2_per_s", "estimator.node_noise_k2_per_s"},
      {"[estimator]\nname = \"kalman\"\n", "rate_noise_k2_per_s3",
       "estimator.rate_noise_k2_per_s3"},
      {"[estimator]\nname = \"kalman\"\n", "manoeuvre_rate_noise_k2_per_s3",
       "estimator.manoeuvre_rate_noise_k2_per_s3"},
      {"[estimator]\nname = \"kalman\"\n", "mode_switch_per_s", "estimator.mode_switch_per_s"},
      {"[estimator]\nname = \"kalman\"\n", "bias_noise_w2_per_s", "estimator.bias_noise_w2_per_s"},
      {"[estimator]\nname = \"kalman\"\n", "sensor_noise_c", "estimator.sensor_noise_c"},
      {"[estimator]\nname = \"kalman\"\n", "pressure_exponent", "estimator.pressure_exponent"},
      {"[chamber]\n", "min_temperature_c", "chamber.min_temperature_c"},
      {"[chamber]\n", "max_temperature_c", "chamber.max_temperature_c"},
      {"[chamber]\n", "min_pressure_kpa", "chamber.min_pressure_kpa"},
      {"[chamber]\n", "max_pressure_kpa", "chamber.max_pressure_kpa"},
      {"[chamber]\n", "max_temperature_rate_c_per_min", "chamber.max_temperature_rate_c_per_min"},
      {"[chamber]\n", "max_pressure_rate_kpa_per_min", "chamber.max_pressure_rate_kpa_per_min"},
      {"[[limit]]\nmetric = \"rmse_c\"\n", "max", "limit[1].max"},
      {"[[limit]]\nmetric = \"r2\"\n", "min", "limit[1].min"},
      {"[[safety]]\nquantity = \"air_c\"\n", "min", "safety[1].min"},
      {"[[safety]]\nquantity = \"pressure_kpa\"\n", "max", "safety[1].max"},
  };
  for (const auto& f : fields) {
    for (const auto& [value, says] : kBadNumbers) {
      const auto name = "campaign_" + f.path + "_" + value;
      add(name, sim(campaign(slug(name), f.table + f.key + " = " + value + "\n")), 3,
          {"'" + f.path + "': ", says});
    }
  }
  for (const auto& key : {"channel", "stale_after_s", "reply_timeout_ms"}) {
    for (const auto& [value, says] : kBadNumbers) {
      const auto name = std::string("campaign_reference_") + key + "_" + value;
      add(name, sim(campaign(slug(name), "", {{"reference", std::string(key) + " = " + value}})), 3,
          {"'instruments.reference." + std::string(key) + "': ", says});
    }
  }

  // 2. Dangerous values that are numbers: the safe state and set points the chamber cannot take.
  add("safe_state_500_C", sim(campaign("safe500", "[safe_state]\ntemperature_c = 500\n")), 3,
      {"'safe_state.temperature_c': ", "the safe temperature 500 °C is outside -40 .. 85 °C",
       "would refuse it on abort"});
  add("safe_state_beyond_own_chamber",
      sim(campaign("safe_own",
                   "[chamber]\nmax_temperature_c = 30\n[safe_state]\ntemperature_c = "
                   "40\n")),
      3, {"'safe_state.temperature_c': ", "outside -40 .. 30 °C", "this campaign's [chamber]"});
  add("safe_pressure_below_chamber", sim(campaign("safe_p", "[safe_state]\npressure_kpa = 5\n")), 3,
      {"'safe_state.pressure_kpa': ", "the safe pressure 5 kPa"});
  add("test_profile_colder_than_chamber",
      sim(campaign("cold_chamber", "[chamber]\nmin_temperature_c = -20\n")), 3,
      {"'test[1].profile': ", "builtin:test1: segment", "asks -40 °C, outside [-20, 85] °C"});
  add("tick_too_short", sim(campaign("tick_short", "[run]\ntick_s = 1e-300\n")), 3,
      {"'run.tick_s': ", "must be in [0.05, 60] s"});
  add("payload_period_too_long", sim(campaign("period_long", "[run]\npayload_period_s = 3600\n")),
      3, {"'run.payload_period_s': ", "must be in [0.01, 60] s"});
  add("gain_negative", sim(campaign("gain_neg", "[estimator]\ngain_w_per_k_s = -1\n")), 3,
      {"'estimator.gain_w_per_k_s': ", "is -1 W/(K s)"});
  add("unknown_estimator_names_name", sim(campaign("est_name", "[estimator]\nname = \"ukf\"\n")), 3,
      {"'estimator.name': ", "unknown estimator 'ukf'"});
  add("bad_connection_names_connection", sim(campaign("conn", "", {{"gauge", "baud = 1"}})), 3,
      {"'instruments.gauge.baud': ", "unknown field"});
  {
    std::string text =
        "[campaign]\nname = \"c\"\n" + instruments() + "[[test]]\nprofile = \"builtin:test1\"\n";
    text.replace(text.find("/tmp/unused/gauge"), 17, "usb:/dev/x");
    add("bad_connection_string", sim(write("badconn.toml", text)), 3,
        {"'instruments.gauge.connection': ", "unknown scheme 'usb'"});
  }
  add("channel_five", sim(campaign("ch5", "", {{"reference", "channel = 5"}})), 3,
      {"'instruments.reference.channel': ", "the fluke-1529 has channels 1 ... 4, not 5"});
  add("channel_fraction", sim(campaign("ch15", "", {{"reference", "channel = 1.5"}})), 3,
      {"'instruments.reference.channel': ", "whole number"});

  // 3. Profiles: every number of a segment, the start, a disturbance.
  const std::vector<std::pair<std::string, std::string>> profile_fields = {
      {"start_temperature_c = 20.0", "profile.start_temperature_c"},
      {"start_pressure_kpa = 100.0", "profile.start_pressure_kpa"},
      {"temperature_c = 0.0", "segment[1].temperature_c"},
      {"pressure_kpa = 60.0", "segment[1].pressure_kpa"},
      {"duration_s = 120", "segment[1].duration_s"},
      {"band_c = 2.0", "segment[2].band_c"},
      {"duration_s = 60", "segment[2].duration_s"},
      {"start_s = 30", "disturbance[1].start_s"},
      {"duration_s = 20", "disturbance[1].duration_s"},
      {"power_w = 0.5", "disturbance[1].power_w"},
      {"max_temperature_rate_c_per_min = 60", "chamber.max_temperature_rate_c_per_min"},
  };
  for (const auto& [line, path] : profile_fields) {
    const auto key = line.substr(0, line.find(' '));
    for (const auto& [value, says] : kBadNumbers) {
      const auto name = "profile_" + path + "_" + value;
      const auto file = write(slug(name) + ".profile.toml", profileWith(line, key + " = " + value));
      add(name, sim(campaign(slug(name), "", {}, file)), 3,
          {"'test[1].profile': ", file + ":", "'" + path + "': ", says});
    }
  }
  {
    const auto file =
        write("nan-ramp.toml", profileWith("temperature_c = 0.0", "temperature_c = nan"));
    add("profile_show_nan_ramp", "profile show " + file, 3,
        {file + ":10: 'segment[1].temperature_c': must be a finite number, got nan"});
  }
  add("profile_show_step_1e-6", "profile show builtin:test1 --csv --step 1e-6", 2,
      {"--step", "must be in [0.001, 86400] s"});
  add("profile_show_step_1e-3_too_many_rows", "profile show builtin:test1 --csv --step 0.001", 2,
      {"rows; at most 1e+06"});
  add("profile_show_step_nan", "profile show builtin:test1 --csv --step nan", 2,
      {"--step needs a number, got 'nan'"});
  add("mission_step_zero", "mission I --step 0", 2, {"--step is 0 s; must be in [0.001"});

  // 4. Models: every number, too many or too few nodes, the heater elsewhere.
  const std::vector<std::pair<std::string, std::string>> model_fields = {
      {"capacity_j_per_k = 1.28", "node[1].capacity_j_per_k"},
      {"air_conductance_w_per_k = 2.63e-4", "node[1].air_conductance_w_per_k"},
      {"conductance_w_per_k = 3.72e-2", "link[1].conductance_w_per_k"},
  };
  for (const auto& [line, path] : model_fields) {
    const auto key = line.substr(0, line.find(' '));
    for (auto [value, says] : kBadNumbers) {
      // A negative conductance is the paper's sign convention, and said so.
      if (value == "-1e300" && path != "node[1].capacity_j_per_k")
        says = "must be a non-negative magnitude in W/K";
      const auto name = "model_" + path + "_" + value;
      const auto file = write(slug(name) + ".model.toml", model(line, key + " = " + value));
      add(name, sim(campaign(slug(name), "[estimator]\nmodel = \"" + file + "\"\n")), 3,
          {"'estimator.model': ", file + ":", "'" + path + "': ", says});
    }
  }
  {
    const auto tiny =
        write("tiny.model.toml", model("capacity_j_per_k = 1.28", "capacity_j_per_k = 1e-300"));
    add("model_capacity_1e-300", sim(campaign("tiny", "[estimator]\nmodel = \"" + tiny + "\"\n")),
        3, {"'node[1].capacity_j_per_k': is 1e-300 J/K; must be in [0.01, 1e+07] J/K"});
    std::string five = model() +
                       "\n[[node]]\nname = \"fifth\"\ncapacity_j_per_k = 10\n"
                       "air_conductance_w_per_k = 1e-3\n";
    const auto five_file = write("five.model.toml", five);
    add("model_five_nodes_against_a_four_sensor_payload",
        sim(campaign("five", "[estimator]\nmodel = \"" + five_file + "\"\n")), 3,
        {"'estimator.model': ", "has 5 node(s); the tvac-payload payload measures 4"});
    std::string three = model();
    const auto cut = three.find("[[node]]\nname = \"surface\"");
    three = three.substr(0, cut);
    const auto three_file = write("three.model.toml", three);
    add("model_three_nodes_against_a_four_sensor_payload",
        sim(campaign("three", "[estimator]\nmodel = \"" + three_file + "\"\n")), 3,
        {"'estimator.model': ", "has 3 node(s)"});
    const auto heater =
        write("heater.model.toml", model("heater_node = \"heater\"", "heater_node = \"surface\""));
    add("model_heater_on_another_node",
        sim(campaign("heater", "[estimator]\nmodel = \"" + heater + "\"\n")), 3,
        {"'estimator.model': ", "puts the heater on node 'surface'"});
    std::string many =
        "format = \"tvac-model/1\"\n[model]\nname = \"many\"\nheater_node = \"n0\"\n";
    for (int i = 0; i < 33; ++i)
      many += "[[node]]\nname = \"n" + std::to_string(i) +
              "\"\ncapacity_j_per_k = 1\nair_conductance_w_per_k = 0.01\n";
    const auto many_file = write("many.model.toml", many);
    add("model_33_nodes", "model show --model " + many_file, 3,
        {"'node': has 33 [[node]] tables; at most 32"});
  }

  // 5. Files that are not what they claim: refused by name before they are opened.
  const auto folder = (fs::path(dir()) / "a-folder").string();
  if (Shared shared; shouldWrite()) fs::create_directories(folder);
  add("campaign_is_a_folder", sim(folder), 3, {folder + ": is a folder, not a file"});
  const auto fifo = (fs::path(dir()) / "a-fifo").string();
  if (Shared shared; shouldWrite()) {
    fs::remove(fifo);
    ::mkfifo(fifo.c_str(), 0600);
  }
  add("campaign_is_a_fifo_without_a_writer", sim(fifo), 3,
      {fifo + ": is a FIFO, not a regular file"});
  add("profile_is_dev_zero", sim(campaign("zero", "", {}, "/dev/zero")), 3,
      {"'test[1].profile': ", "/dev/zero: is a character device, not a regular file"});
  add("model_is_dev_urandom", sim(campaign("urandom", "[estimator]\nmodel = \"/dev/urandom\"\n")),
      3, {"'estimator.model': ", "/dev/urandom: is a character device"});
  add("profile_is_a_folder", sim(campaign("pfolder", "", {}, folder)), 3,
      {"'test[1].profile': ", "is a folder, not a file"});
  add("campaign_missing", sim(dir() + "/no-such.toml"), 3,
      {"no-such.toml: cannot open the file: No such file or directory"});
  add("campaign_empty", sim(write("empty.toml", "")), 3,
      {"empty.toml:", "'campaign': is required (a [campaign] table) but missing"});
  {
    const auto big = (fs::path(dir()) / "big.toml").string();
    if (shouldWrite()) std::ofstream(big) << std::string(5u << 20, '#');
    add("campaign_over_the_size_cap", sim(big), 3,
        {"big.toml: is 5242880 bytes; a file of this kind is at most 4194304"});
  }
  add("campaign_binary_garbage",
      sim(write("garbage.toml", std::string("\x7f\x45\x4c\x46\x02\x01", 6))), 3,
      {"garbage.toml:1: not valid TOML"});
  add("toml_newline_in_a_table_header", sim(write("header.toml", "[\nx]\n")), 3,
      {"header.toml:1: not valid TOML"});
  add("toml_non_ascii_outside_a_string",
      sim(write("cyrillic.toml",
                "a = \xd0\xbf"
                "9.0\n")),
      3, {"cyrillic.toml:1: not valid TOML: a character other than ASCII outside a string"});
  add("toml_non_ascii_bare_key", sim(write("key.toml", "[campaign]\n\xd0\xbf = 1\n")), 3,
      {"key.toml:2: not valid TOML"});

  // 6. Options: a bad value is a usage error (2), named.
  const auto good = [] {
    Shared shared;
    return campaign("good", "");
  }();
  for (const auto& [value, says] : std::vector<std::pair<std::string, std::string>>{
           {"0", "--speed is 0 x; must be in [0.01, 5000] x"},
           {"-1", "--speed is -1 x"},
           {"1e-9", "--speed is 1e-09 x"},
           {"1e9", "--speed is 1e+09 x"},
           {"nan", "--speed needs a number, got 'nan'"},
           {"fast", "--speed needs a number, got 'fast'"}}) {
    add("run_speed_" + value, "run --simulate --speed " + value + " " + good, 2, {says});
  }
  add("run_seed_negative", "run --simulate --seed -1 " + good, 2, {"--seed must not be negative"});
  add("run_unknown_option", "run --simulate --sped 10 " + good, 2, {"unknown option '--sped'"});
  add("run_report_format", "run --simulate --report-format docx " + good, 2, {"--report-format"});
  const auto log = [] {
    Shared shared;
    return write("ok-log.csv",
                 "# tvac-log/1\n# sample_period_s: 4\nt_s,T0_c,T1_c,T2_c,T3_c,heater_w,"
                 "T4_ref_c\n0,20,20,20,20,0,20\n4,20,20,20,20,0,20\n");
  }();
  for (const auto& [value, says] : std::vector<std::pair<std::string, std::string>>{
           {"nan", "--gain must be a finite number in (0, 10] W/(K s), got nan"},
           {"-1", "--gain is -1 W/(K s)"},
           {"0", "--gain is 0 W/(K s)"},
           {"1,2", "--gain has 2 values; give one, or one per node (4 for paper-table3)"},
           {"abc", "--gain: 'abc' is not a number"}}) {
    add("replay_gain_" + value, "replay " + log + " --no-series --gain " + value, 2, {says});
  }
  add("replay_estimator_bogus", "replay " + log + " --no-series --estimator bogus", 2,
      {"--estimator 'bogus' is not one of: physical, paper, kalman, kalman-lag, rts"});
  add("replay_settle_negative", "replay " + log + " --no-series --settle -1", 2,
      {"--settle is -1 s"});
  add("replay_kf_noise_negative", "replay " + log + " --no-series --kf-node-noise -1", 2,
      {"--kf-node-noise is -1 K^2/s"});
  add("replay_kf_sensor_zero", "replay " + log + " --no-series --kf-sensor-noise 0", 2,
      {"--kf-sensor-noise is 0 K; must be in (0, 10] K"});
  add("replay_init_bad", "replay " + log + " --no-series --init soon", 2, {"--init takes"});

  // 7. Logs: what is malformed names its line and column; a missing value is not malformed.
  const std::string head =
      "# tvac-log/1\n# sample_period_s: 4\nt_s,segment,T0_c,T1_c,T2_c,T3_c,heater_w,T4_ref_c\n";
  auto logCase = [&](const std::string& name, const std::string& rows,
                     std::vector<std::string> says) {
    const auto file = write(name + ".csv", head + "0,0,20,20,20,20,0,20\n" + rows);
    add("log_" + name, "replay " + file + " --no-series", 3, std::move(says));
  };
  logCase("segment_1e30", "4,1e30,20,20,20,20,0,20\n",
          {":5: 'segment': a segment is a whole number in [0, 10000]"});
  logCase("segment_nan", "4,nan,20,20,20,20,0,20\n", {":5: 'segment': a segment is a whole"});
  logCase("segment_negative", "4,-1,20,20,20,20,0,20\n", {":5: 'segment':"});
  logCase("segment_fraction", "4,1.5,20,20,20,20,0,20\n", {":5: 'segment':"});
  logCase("infinite_value", "4,0,inf,20,20,20,0,20\n", {":5: 'T0_c': not a finite number: 'inf'"});
  logCase("time_missing", ",0,20,20,20,20,0,20\n", {":5: 't_s': the time is missing"});
  logCase("time_backwards", "4,0,20,20,20,20,0,20\n2,0,20,20,20,20,0,20\n",
          {":6: 't_s': time 2.000000 s goes back (line 5 has 4.000000 s)"});
  logCase("two_rows_at_one_time", "4,0,20,20,20,20,0,20\n4,0,21,20,20,20,0,20\n",
          {":6: 't_s': two different rows at 4.000000 s (this one and line 5)"});
  logCase("period_hint_contradicted", "1,0,20,20,20,20,0,20\n2,0,20,20,20,20,0,20\n",
          {":2: 'sample_period_s': says 4 s, but the rows are 1 s apart"});
  logCase("text_value", "4,0,warm,20,20,20,0,20\n", {":5: 'T0_c': not a number: 'warm'"});
  logCase("too_many_fields", "4,0,20,20,20,20,0,20,1\n", {":5: more fields than the header's 8"});
  logCase("truncated_line", "4,0,20,20\n", {":5: 4 fields where the header has 8 columns"});
  logCase("long_line", "4,0,20,20,20,20,0," + std::string(70000, '2') + "\n",
          {"a line longer than 65536 bytes"});
  add("log_is_a_fifo", "replay " + fifo + " --no-series", 3, {"is a FIFO, not a regular file"});
  add("log_missing_column", "replay " + write("nocol.csv", "t_s,T0_c\n0,1\n") + " --no-series", 3,
      {"nocol.csv:1: 'T1_c': the header has no such column"});

  // 7b. Lab filters (issue #29: each printed "0 run(s)" and exit 0), refused before any server
  // is asked (port 1: nothing listens).
  const std::string lab = "lab runs postgresql://tvac@127.0.0.1:1/lab ";
  add("lab_verdict_unknown", lab + "--verdict bogus", 2, {"--verdict 'bogus' is not a run state"});
  add("lab_verdict_upper_case", lab + "--verdict PASSED", 2, {"--verdict 'PASSED'"});
  add("lab_since_word", lab + "--since yesterday", 2, {"--since 'yesterday' is not an ISO 8601"});
  add("lab_since_month_13", lab + "--since 2026-13-45", 2, {"--since '2026-13-45'"});
  add("lab_since_no_dashes", lab + "--since 20261219", 2, {"--since '20261219'"});
  add("lab_since_not_leap", lab + "--since 2026-02-29", 2, {"--since '2026-02-29'"});
  add("lab_password_in_query", "lab runs 'postgresql://tvac@127.0.0.1:1/lab?password=s3cret'", 2,
      {"URL: 'postgresql://tvac@127.0.0.1:1/lab?...' carries a secret in its query ('password')"});

  // 8. Records: another SQLite file, a newer schema.
  const auto other = (fs::path(dir()) / "other.sqlite").string();
  if (Shared shared; shouldWrite()) {
    fs::remove(other);
    sqlite3* db = nullptr;
    sqlite3_open(other.c_str(), &db);
    sqlite3_exec(db, "CREATE TABLE inventory (item TEXT);", nullptr, nullptr, nullptr);
    sqlite3_close(db);
  }
  add("run_db_is_another_sqlite_file", "run --simulate --no-report --db " + other + " " + good, 3,
      {other + ": is an SQLite database but not a tvac-bench record (its tables: inventory)"});
  add("report_on_another_sqlite_file", "report " + other, 3,
      {other + ": not a tvac-bench campaign record"});
  const auto future = (fs::path(dir()) / "future.db").string();
  if (Shared shared; shouldWrite()) {
    fs::remove(future);
    sqlite3* db = nullptr;
    sqlite3_open(future.c_str(), &db);
    sqlite3_exec(db,
                 "CREATE TABLE schema_info (version INTEGER NOT NULL); INSERT INTO schema_info "
                 "VALUES (99); CREATE TABLE runs (id INTEGER PRIMARY KEY, state TEXT);",
                 nullptr, nullptr, nullptr);
    sqlite3_close(db);
  }
  add("run_db_of_a_future_schema", "run --simulate --no-report --db " + future + " " + good, 3,
      {future + ": was written by a newer tvac-bench (record schema 99)", "will not append to it"});
  add("report_of_a_future_schema", "report " + future, 3,
      {future + ": was written by a newer tvac-bench (record schema 99)"});
  return out;
}

const std::vector<Case>& allCases() {
  static const std::vector<Case> kCases = cases();
  return kCases;
}

class MalformedInput : public ::testing::TestWithParam<std::size_t> {};

TEST(MalformedInputs, TheTableHoldsAtLeastTheIssuesBreadth) { EXPECT_GE(allCases().size(), 178u); }

TEST_P(MalformedInput, IsRefusedNamingWhereBeforeAnythingStarts) {
  fs::create_directories(dir());
  g_writing = true;
  g_target = GetParam();
  const auto built = cases();  // this time with this case's files
  ASSERT_EQ(built.size(), allCases().size());
  const auto& c = built[GetParam()];
  ASSERT_EQ(c.name, allCases()[GetParam()].name);
  // Simulators would make their folder in $TMPDIR: one of this case's own, which must stay empty.
  const auto tmp = (fs::path(dir()) / "tmp").string();
  fs::create_directories(tmp);
  // Bounded: a FIFO with no writer, or a busy loop, would hang a reader that opened it.
  const auto r =
      tvac::testing::runCommand("TMPDIR=" + tmp + " timeout 20 " + std::string(TVAC_BENCH_EXE) +
                                " " + c.command + " </dev/null");
  EXPECT_EQ(r.code, c.code) << c.command << "\n" << r.output;
  for (const auto& f : c.fragments) {
    EXPECT_NE(r.output.find(f), std::string::npos) << "missing: " << f << "\n" << r.output;
  }
  EXPECT_EQ(r.output.find("simulators on"), std::string::npos) << "a simulator started";
  EXPECT_TRUE(fs::is_empty(tmp)) << "a simulator folder appeared";
  std::error_code ec;
  fs::remove_all(dir(), ec);
}

INSTANTIATE_TEST_SUITE_P(Cases, MalformedInput, ::testing::Range<std::size_t>(0, allCases().size()),
                         [](const ::testing::TestParamInfo<std::size_t>& param) {
                           return allCases()[param.param].name;
                         });

}  // namespace
