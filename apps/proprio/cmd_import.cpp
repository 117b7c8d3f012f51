// proprio import bag BAG --map MAP.yaml --out DIR [--robot NAME|robot.yaml]
// proprio import iit DIR --out OUT [--robot hyq] [--imu NAME] [--terrain ...] [--gt-velocity none|world|body]
//                    [--vicon-rate HZ] [--vicon-offset S]
//
// import bag converts a ROS1 bag into a dataset folder by a map (datasets/bag/README.md, "Import
// a bag"): proprio::bag::parseImportMap, importBag, writeImport. Prints per stream the topic,
// messages, rows, duplicates dropped, messages sorted, rate, span and gaps (also in
// DIR/import.json). import iit reads a folder of an IIT layout, told by its files (datasets/IIT.md):
// the state-estimation benchmark's sensor_data.csv + groundtruth.csv (readIitBenchmark) or the DLS
// dataset's sensors.csv + vicon.csv (readIit); then writeDataset. Any problem is an InputError (exit code
// 2) and nothing is written to the output folder.
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>

#include "commands.hpp"
#include "proprio/bag/bag_reader.hpp"
#include "proprio/bag/import.hpp"
#include "proprio/bag/import_map.hpp"
#include "proprio/core/error.hpp"
#include "proprio/core/robot_loader.hpp"
#include "proprio/datasets/iit.hpp"
#include "proprio/datasets/io.hpp"

namespace {

namespace fs = std::filesystem;

struct ImportBagArgs {
  std::string bag;
  std::string map;
  std::string out;
  std::string robot;
};

void printReport(const proprio::bag::ImportReport& r, const std::string& out) {
  std::printf("imported %s with %s (robot %s); t = stamp - %lld.%09lld s\n", r.bag.c_str(), r.map.c_str(), r.robot.c_str(),
              static_cast<long long>(r.t_origin_ns / 1000000000), static_cast<long long>(r.t_origin_ns % 1000000000));
  std::printf("  %-15s  %-20s  %-7s  %8s  %8s  %6s  %6s  %9s  %10s  %10s  %10s  %4s\n", "file", "topic", "time", "messages", "rows",
              "dupl.", "sorted", "rate [Hz]", "first [s]", "last [s]", "span [s]", "gaps");
  for (const auto& s : r.streams)
    std::printf("  %-15s  %-20s  %-7s  %8zu  %8zu  %6zu  %6zu  %9.1f  %10.3f  %10.3f  %10.3f  %4zu\n", s.file.c_str(), s.topic.c_str(),
                s.time == proprio::bag::TimeSource::kHeader ? "header" : "receive", s.messages, s.rows, s.duplicates, s.out_of_order,
                s.rate_hz, s.t_first, s.t_last, s.t_last - s.t_first, s.gaps.size());
  for (const auto& s : r.streams)
    for (const auto& g : s.gaps) std::printf("  gap in %s: %.6f s after t = %.6f s\n", s.file.c_str(), g.length_s, g.t);
  for (const auto& n : r.notes) std::printf("  note: %s\n", n.c_str());
  std::printf("  wrote %s\n", out.c_str());
}

void runImportBag(const ImportBagArgs& a) {
  proprio::bag::ImportMap map = proprio::bag::parseImportMap(a.map);
  if (!a.robot.empty()) {
    // --robot: a shipped robot's name, or a robot.yaml.
    const auto names = proprio::shippedRobotNames();
    map.robot = {};
    if (std::find(names.begin(), names.end(), a.robot) != names.end()) {
      map.robot.name = a.robot;
    } else if (fs::is_regular_file(a.robot)) {
      map.robot.config = a.robot;
    } else {
      std::string list;
      for (const auto& n : names) list += (list.empty() ? "" : ", ") + n;
      throw proprio::InputError(proprio::ErrorKind::kIo, a.robot, 0, 0,
                                "--robot: neither a shipped robot (" + list + ") nor an existing robot.yaml");
    }
  }
  const proprio::bag::BagReader bag(a.bag);
  const proprio::bag::ImportResult result = proprio::bag::importBag(bag, map);
  proprio::bag::writeImport(result, a.out);
  printReport(result.report, a.out);
}

struct ImportIitArgs {
  std::string dir;
  std::string out;
  std::string imu;  ///< empty: the layout's default (DLS kvh1775, benchmark the base frame)
  proprio::data::IitImportOptions options;
  proprio::data::IitBenchmarkImportOptions bench;
  bool vicon_given = false;      ///< --vicon-rate or --vicon-offset given (DLS only)
  bool velocity_given = false;   ///< --gt-velocity given (benchmark only)
};

void writeImported(const proprio::data::Dataset& ds, const std::string& out) {
  if (fs::exists(out) && !fs::is_directory(out))
    throw proprio::InputError(proprio::ErrorKind::kIo, out, 0, 0, "exists and is not a folder: the output of proprio import iit is a dataset folder");
  proprio::data::writeDataset(ds, out);
}

void runImportIitDls(ImportIitArgs a) {
  if (a.velocity_given)
    throw proprio::InputError(proprio::ErrorKind::kBadOption, "--gt-velocity", 0, 0,
                              "only for the benchmark layout (sensor_data.csv); " + a.dir + " is the DLS layout (sensors.csv)");
  a.options.imu = a.imu.empty() ? "kvh1775" : a.imu;
  a.options.robot = a.bench.robot;
  a.options.terrain = a.bench.terrain;
  const proprio::data::Dataset ds = proprio::data::readIit(a.dir, a.options);
  writeImported(ds, a.out);
  const auto& t = ds.imu.t;
  std::printf("imported %s (IIT DLS layout, robot %s, IMU %s): %zu sensor rows, t = %.6f .. %.6f s", a.dir.c_str(),
              a.options.robot.c_str(), a.options.imu.c_str(), t.size(), t.front(), t.back());
  if (ds.groundtruth)
    std::printf(", %zu vicon rows at %g Hz\n", ds.groundtruth->size(), a.options.vicon_rate_hz);
  else
    std::printf(", no vicon.csv\n");
  for (const auto& [key, value] : ds.meta.source)
    if (key != "generator") std::printf("  %s: %s\n", key.c_str(), value.c_str());
  std::printf("  wrote %s\n", a.out.c_str());
}

void runImportIitBenchmark(ImportIitArgs a) {
  if (a.vicon_given)
    throw proprio::InputError(proprio::ErrorKind::kBadOption, a.options.vicon_offset_s != 0.0 ? "--vicon-offset" : "--vicon-rate", 0, 0,
                              "only for the DLS layout (sensors.csv, vicon.csv); " + a.dir + " is the benchmark layout (sensor_data.csv)");
  a.bench.imu = a.imu;
  const proprio::data::Dataset ds = proprio::data::readIitBenchmark(a.dir, a.bench);
  writeImported(ds, a.out);
  const auto& t = ds.imu.t;
  std::printf("imported %s (IIT state-estimation benchmark layout, robot %s, IMU %s): %zu sensor rows, t = %.6f .. %.6f s", a.dir.c_str(),
              a.bench.robot.c_str(), a.imu.empty() ? "in the base frame" : a.imu.c_str(), t.size(), t.front(), t.back());
  if (ds.groundtruth)
    std::printf(", %zu ground-truth rows\n", ds.groundtruth->size());
  else
    std::printf(", no groundtruth.csv\n");
  for (const auto& [key, value] : ds.meta.source)
    if (key != "generator") std::printf("  %s: %s\n", key.c_str(), value.c_str());
  std::printf("  wrote %s\n", a.out.c_str());
  std::printf("  hint: joints.csv has no torques, so run with the given contact flags: proprio run --dataset %s --config FILE, "
              "FILE setting per estimator contact.source: given (e.g. \"filter:\\n  contact:\\n    source: given\")\n",
              a.out.c_str());
}

void runImportIit(const ImportIitArgs& a) {
  a.bench.validate();
  if (proprio::data::detectIitLayout(a.dir) == proprio::data::IitLayout::kBenchmark)
    runImportIitBenchmark(a);
  else
    runImportIitDls(a);
}

PROPRIO_COMMAND({"import", "Convert a recording into a dataset folder (import bag: a ROS1 bag, by a map; import iit: the IIT benchmark or DLS CSV layouts)", 16, [](CLI::App& sub) {
                   sub.require_subcommand(1);
                   CLI::App* bag = sub.add_subcommand("bag", "A ROS1 bag into a dataset folder, by a map (datasets/bag/README.md)");
                   auto a = std::make_shared<ImportBagArgs>();
                   bag->add_option("BAG", a->bag, "A ROS1 bag (format 2.0)")->required();
                   bag->add_option("--map", a->map, "The map: topics and fields to streams and columns (datasets/bag/maps/)")->required();
                   bag->add_option("--out", a->out, "Dataset folder to write")->required();
                   bag->add_option("--robot", a->robot, "Overrides the map's robot: a shipped robot's name or a robot.yaml");
                   bag->callback([a] { runImportBag(*a); });

                   CLI::App* iit = sub.add_subcommand("iit", "A folder of an IIT layout into a dataset folder (datasets/IIT.md): the state-estimation benchmark (sensor_data.csv, groundtruth.csv) or the DLS dataset (sensors.csv, vicon.csv), told by the files");
                   auto b = std::make_shared<ImportIitArgs>();
                   iit->add_option("DIR", b->dir, "An IIT folder: sensor_data.csv (+ groundtruth.csv), or sensors.csv (with its header, + vicon.csv)")->required();
                   iit->add_option("--out", b->out, "Dataset folder to write")->required();
                   iit->add_option("--robot", b->bench.robot, "A shipped robot with joints <leg>_<haa|hfe|kfe>_joint for the layout's LF..RH HAA..KFE")->capture_default_str();
                   iit->add_option("--imu", b->imu, "The IMU mount: a robot IMU name (DLS: kvh1775 (B2_*, default) or gx5 (B_*)); benchmark default: the base frame");
                   iit->add_option("--terrain", b->bench.terrain, "meta.yaml terrain label: rigid, soft or mixed (the files do not say)")->capture_default_str();
                   iit->add_option("--gt-velocity", b->bench.gt_velocity, "benchmark groundtruth.csv vx,vy,vz: none (not imported), world or body (their frame is not documented)")->capture_default_str();
                   iit->add_option("--vicon-rate", b->options.vicon_rate_hz, "DLS vicon.csv rate [Hz] (it has no time column)")->capture_default_str();
                   iit->add_option("--vicon-offset", b->options.vicon_offset_s, "DLS vicon.csv row 0 at the first sensors.csv time + this [s]")->capture_default_str();
                   iit->callback([b, iit] {
                     b->vicon_given = iit->count("--vicon-rate") + iit->count("--vicon-offset") > 0;
                     b->velocity_given = iit->count("--gt-velocity") > 0;
                     runImportIit(*b);
                   });
                 }});

}  // namespace
