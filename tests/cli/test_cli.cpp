// rotkit-legoland as users script it: exit codes, one-line reasons, the JSON
// the README documents, and hostile input (issues #6 and #7). The program runs as a
// child process; its stdout and stderr go to files in a scratch directory.

#include "support/catch.hpp"

#include <rotkit/constants.hpp>
#include <rotkit/groups.hpp>
#include <rotkit/legoland/camera.hpp>
#include <rotkit/orthonormalize.hpp>
#include <rotkit/rotation.hpp>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>

#include <spawn.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "legoland/exif_writer.hpp"
#include "legoland/lens.hpp"
#include <rotkit/legoland/demo_scene.hpp>
#include "support/sanitizers.hpp"
#include "synthetic/scene.hpp"

extern char** environ;  // posix_spawn passes it on

using nlohmann::json;

namespace {

using rotkit::kDegree;
// AddressSanitizer's shadow memory and quarantine multiply the footprint.
constexpr long kPeakRssBoundMb = rotkit_test::kUnderSanitizer ? 768 : 200;

struct Outcome {
  int code = -1;  // exit status; -1 when the program died of a signal
  std::string out, err;
  long peak_rss_kb = 0;  // of this run's processes (wait4: the shell and the program it ran)
  double seconds = 0;
};

std::string scratch(const std::string& name) {
  static const std::filesystem::path dir = [] {
    std::filesystem::path d = std::filesystem::path(ROTKIT_CLI_SCRATCH) / std::to_string(::getpid());
    std::filesystem::create_directories(d);
    return d;
  }();
  return (dir / name).string();
}

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

void write_file(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
}

std::string quoted(const std::string& s) { return "'" + s + "'"; }

Outcome run_cli(const std::string& args) {
  static int counter = 0;
  const std::string base = scratch("run" + std::to_string(++counter));
  const std::string command = quoted(ROTKIT_LEGOLAND_EXE) + " " + args + " >" + quoted(base + ".out") + " 2>" +
                              quoted(base + ".err") + " </dev/null";
  // The shell is spawned and reaped by wait4, whose usage is that of this
  // child and of what it reaped, alone: getrusage(RUSAGE_CHILDREN) would
  // give the largest child of the whole test process so far.
  const char* argv[] = {"/bin/sh", "-c", command.c_str(), nullptr};
  const auto t0 = std::chrono::steady_clock::now();
  pid_t pid = 0;
  int status = 0;
  rusage usage{};
  const bool ran = ::posix_spawn(&pid, "/bin/sh", nullptr, nullptr, const_cast<char* const*>(argv), environ) == 0 &&
                   ::wait4(pid, &status, 0, &usage) == pid;
  Outcome o;
  o.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (ran && WIFEXITED(status)) o.code = WEXITSTATUS(status);
  o.out = slurp(base + ".out");
  o.err = slurp(base + ".err");
  o.peak_rss_kb = usage.ru_maxrss;
  return o;
}

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

/// A usage error: exit 2 and exactly one line on stderr that contains `reason`.
void require_usage_error(const Outcome& o, const std::string& reason) {
  INFO("stderr: " << o.err << "stdout: " << o.out);
  CHECK(o.code == 2);
  CHECK(lines_of(o.err).size() == 1);
  CHECK(o.err.find(reason) != std::string::npos);
  CHECK(o.out.empty());
}

rotkit::Rotationd rotation_of(const json& j) {
  Eigen::Matrix3d m;
  for (std::size_t r = 0; r < 3; ++r)
    for (std::size_t c = 0; c < 3; ++c) m(Eigen::Index(r), Eigen::Index(c)) = j.at(r).at(c).get<double>();
  return rotkit::Rotationd::from_matrix(m);
}

double error_deg(const rotkit::Rotationd& a, const rotkit::Rotationd& b) { return rotkit_synthetic::frame_error_deg(a, b); }

std::string segments_text(const std::vector<rotkit::legoland::Segment>& segments, const std::string& eol = "\n") {
  std::string text;
  char buf[160];
  for (const auto& s : segments) {
    std::snprintf(buf, sizeof buf, "%.6f,%.6f,%.6f,%.6f", s.start.x(), s.start.y(), s.end.x(), s.end.y());
    text += buf + eol;
  }
  return text;
}

std::string size_of(const rotkit_synthetic::Scene&) { return "640x480"; }

std::string camera_args(const rotkit_synthetic::Scene& s, bool with_c) {
  char buf[160];
  std::snprintf(buf, sizeof buf, " --principal-point %.9f,%.9f", s.io.principal_point.x(), s.io.principal_point.y());
  std::string args = buf;
  if (with_c) {
    std::snprintf(buf, sizeof buf, " --principal-distance %.9f", s.io.principal_distance);
    args += buf;
  }
  return args;
}

/// A scene written as a segments file with the things real files have: a
/// header line, comments, blank lines and Windows line endings.
std::string write_scene(const rotkit_synthetic::Scene& scene, const std::string& name) {
  const std::string path = scratch(name);
  write_file(path, "x1,y1,x2,y2\r\n# a synthetic legoland scene\r\n\r\n" + segments_text(scene.segments, "\r\n") +
                       "# end\r\n");
  return path;
}

rotkit_synthetic::Scene scene_with_seed(std::uint64_t seed, int per_direction = 12, int background = 20) {
  std::mt19937_64 rng(seed);
  rotkit_synthetic::SceneOptions options;
  options.segments_per_direction = per_direction;
  options.background_segments = background;
  options.endpoint_sigma = 0.5;
  return rotkit_synthetic::make_scene(rng, options);
}

const std::string& demo_image() {
  static const std::string path = [] {
    const std::string p = scratch("demo.png");
    REQUIRE(cv::imwrite(p, rotkit::legoland::demo::render_demo_scene().image));
    return p;
  }();
  return path;
}

}  // namespace

TEST_CASE("the demo renders a scene, estimates its rotation within 1 degree and exits 0", "[cli][demo]") {
  const Outcome plain = run_cli("--demo");
  INFO(plain.err);
  REQUIRE(plain.code == 0);
  CHECK(plain.out.find("error") != std::string::npos);
  CHECK(plain.out.find("principal distance") != std::string::npos);

  const Outcome no_arguments = run_cli("");
  CHECK(no_arguments.code == 0);
  CHECK(no_arguments.out.find("Demo") != std::string::npos);

  const Outcome o = run_cli("--demo --json");
  REQUIRE(o.code == 0);
  const json j = json::parse(o.out);
  CHECK(j.at("status") == "ok");
  CHECK(j.at("method") == "grouping");
  CHECK(j.at("error_deg").get<double>() < 1.0);
  // The fields the README lists, with their shapes.
  REQUIRE(j.at("rotation").size() == 3);
  for (const auto& row : j.at("rotation")) CHECK(row.size() == 3);
  const rotkit::Rotationd r = rotation_of(j.at("rotation"));
  CHECK_THAT(error_deg(r, rotation_of(j.at("truth").at("rotation"))),
             Catch::Matchers::WithinAbs(j.at("error_deg").get<double>(), 1e-9));
  REQUIRE(j.at("vanishing_points").size() == 3);
  for (const auto& p : j.at("vanishing_points")) CHECK(p.size() == 3);
  CHECK(j.at("principal_point").size() == 2);
  CHECK(j.at("principal_distance").get<double>() > 0);
  CHECK(j.at("principal_distance_source") == "vanishing_points");
  CHECK(j.at("labels").size() == j.at("segments").size());
  CHECK(j.at("segments").size() > 50);
  for (const char* t : {"decode", "detection", "estimation", "total"}) CHECK(j.at("timings_ms").at(t).get<double>() >= 0);
  const double c_truth = j.at("truth").at("principal_distance").get<double>();
  CHECK(std::abs(j.at("principal_distance").get<double>() - c_truth) < 0.05 * c_truth);

  const Outcome sphere = run_cli("--demo --json --method sphere");
  REQUIRE(sphere.code == 0);
  CHECK(json::parse(sphere.out).at("error_deg").get<double>() < 1.0);
}

TEST_CASE("the README shows the demo's output, docs/cli.md the JSON's keys and the batch status, as they are", "[cli][readme]") {
  const std::string readme = slurp(std::string(ROTKIT_SOURCE_DIR) + "/README.md");
  const std::string start = "$ rotkit-legoland --demo\n";
  const std::size_t from = readme.find(start);
  REQUIRE(from != std::string::npos);
  const std::size_t to = readme.find("```", from);
  const std::vector<std::string> shown = lines_of(readme.substr(from + start.size(), to - from - start.size()));
  const Outcome demo = run_cli("--demo");
  REQUIRE(demo.code == 0);
  const std::vector<std::string> printed = lines_of(demo.out);
  REQUIRE(shown.size() == printed.size());
  for (std::size_t i = 0; i < shown.size(); ++i) {
    if (printed[i].rfind("  timings ", 0) == 0) continue;  // they vary from run to run
    CHECK(shown[i] == printed[i]);
  }
  // the reference of the JSON's keys and the batch status is docs/cli.md
  const std::string cli_doc = slurp(std::string(ROTKIT_SOURCE_DIR) + "/docs/cli.md");
  const json record = json::parse(run_cli(quoted(demo_image()) + " --json").out);
  const std::size_t keys_from = cli_doc.find("with the keys `input`");
  REQUIRE(keys_from != std::string::npos);
  const std::string key_text = cli_doc.substr(keys_from, cli_doc.find("(a test", keys_from) - keys_from);
  for (const auto& item : record.items()) {
    INFO(item.key());
    CHECK(key_text.find("`" + item.key() + "`") != std::string::npos);
  }
  CHECK(cli_doc.find("\"status\": \"unreadable\"") != std::string::npos);
  // every option of --help is documented there
  const std::string help = run_cli("--help").out;
  int options = 0;
  for (std::size_t at = help.find("--"); at != std::string::npos; at = help.find("--", at + 2)) {
    std::size_t end = at + 2;
    while (end < help.size() && (std::isalnum(static_cast<unsigned char>(help[end])) || help[end] == '-')) ++end;
    const std::string option = help.substr(at, end - at);
    if (option.size() <= 2) continue;
    ++options;
    INFO(option);
    CHECK(cli_doc.find("`" + option) != std::string::npos);
  }
  CHECK(options >= 15);
  // where the programs land: the README names the examples/ folder of the
  // release tree (tools/dev.sh builds the demo there), where this very program is
  // built in its own tree (release, or sanitize under the sanitizers)
  const std::filesystem::path exe(ROTKIT_LEGOLAND_EXE);
  CHECK(exe.parent_path().filename() == "examples");
  CHECK(exe.filename() == "rotkit-legoland");
  CHECK(readme.find("The programs land in `build/release/examples/`: `rotkit-legoland`") != std::string::npos);
  CHECK(slurp(std::string(ROTKIT_SOURCE_DIR) + "/tools/dev.sh").find("build/release/examples/rotkit-legoland") !=
        std::string::npos);
  CHECK(readme.find("cmake --install build/release --prefix") != std::string::npos);
}

TEST_CASE("a segments file with a header, comments and CRLF gives the scene's rotation", "[cli][segments]") {
  for (const std::string method : {"grouping", "sphere"}) {
    for (std::uint64_t seed : {11u, 12u, 13u}) {
      const rotkit_synthetic::Scene scene = scene_with_seed(seed);
      const std::string file = write_scene(scene, "scene" + std::to_string(seed) + ".csv");
      const Outcome o = run_cli("--segments " + quoted(file) + " --size " + size_of(scene) + camera_args(scene, true) +
                                " --method " + method + " --json");
      INFO(method << " seed " << seed << ": " << o.err);
      REQUIRE(o.code == 0);
      const json j = json::parse(o.out);
      CHECK(j.at("method") == method);
      CHECK(j.at("principal_distance_source") == "given");
      CHECK_THAT(j.at("principal_distance").get<double>(), Catch::Matchers::WithinRel(scene.io.principal_distance, 1e-9));
      CHECK(j.at("segment_counts").at("read").get<std::size_t>() == scene.segments.size());
      CHECK(j.at("labels").size() == scene.segments.size());
      CHECK(error_deg(rotation_of(j.at("rotation")), scene.rotation) < 0.5);
    }
  }
}

TEST_CASE("without --principal-distance the principal distance is estimated and says so", "[cli][segments]") {
  int estimated = 0;
  for (std::uint64_t seed : {21u, 22u, 23u, 24u}) {
    const rotkit_synthetic::Scene scene = scene_with_seed(seed, 20, 10);
    const std::string file = write_scene(scene, "uncalibrated" + std::to_string(seed) + ".csv");
    const Outcome o = run_cli("--segments " + quoted(file) + " --size 640x480" + camera_args(scene, false) + " --json");
    INFO("seed " << seed << ": " << o.err);
    REQUIRE(o.code == 0);
    const json j = json::parse(o.out);
    // Either the vanishing points gave c, or it is the assumed one: the
    // larger image side (a normal lens), with a note saying why.
    const std::string source = j.at("principal_distance_source").get<std::string>();
    const double c = j.at("principal_distance").get<double>();
    REQUIRE((source == "vanishing_points" || source == "assumed"));
    CHECK(j.at("principal_distance_estimated").get<bool>() == (source == "vanishing_points"));
    if (source == "assumed") {
      CHECK(c == 640.0);
      CHECK_FALSE(j.at("principal_distance_note").get<std::string>().empty());
      continue;
    }
    ++estimated;
    CHECK(std::abs(c - scene.io.principal_distance) < 0.05 * scene.io.principal_distance);
    CHECK(j.at("principal_distance_sigma").get<double>() > 0);
    CHECK(error_deg(rotation_of(j.at("rotation")), scene.rotation) < 1.0);
  }
  CHECK(estimated >= 3);
}

TEST_CASE("segments without an image: --size only where the principal point or the overlay needs it", "[cli][segments]") {
  const rotkit_synthetic::Scene scene = scene_with_seed(31);
  const std::string file = write_scene(scene, "no_size.csv");
  // a given principal point: no size needed, with or without c
  for (bool with_c : {true, false}) {
    const Outcome o = run_cli("--segments " + quoted(file) + camera_args(scene, with_c) + " --json");
    INFO(o.err);
    REQUIRE(o.code == 0);
    const json j = json::parse(o.out);
    CHECK(j.at("image_size").is_null());
    CHECK(error_deg(rotation_of(j.at("rotation")), scene.rotation) < 1.0);
  }
  // the default principal point (the image centre) and the overlay need it
  require_usage_error(run_cli("--segments " + quoted(file) + " --principal-distance 600"), "needs --size");
  require_usage_error(run_cli("--segments " + quoted(file) + camera_args(scene, true) + " --overlay " +
                              quoted(scratch("no_size.png"))),
                      "needs --size");
}

TEST_CASE("several images at once (--jobs), the results in input order", "[cli][image]") {
  const std::string image = demo_image();
  const std::string absent = quoted(scratch("absent_for_jobs.png"));
  const std::string inputs = quoted(image) + " " + absent + " " + quoted(image) + " " + quoted(image);
  const Outcome serial = run_cli(inputs + " --json --jobs 1");
  const Outcome parallel = run_cli(inputs + " --json --jobs 3");
  const Outcome every_core = run_cli(inputs + " --json");
  for (const Outcome* o : {&serial, &parallel, &every_core}) {
    INFO(o->err);
    CHECK(o->code == 2);  // the absent image
    const std::vector<std::string> lines = lines_of(o->out);
    REQUIRE(lines.size() == 4);
    CHECK(json::parse(lines[0]).at("status") == "ok");
    CHECK(json::parse(lines[1]).at("status") == "unreadable");
    CHECK(json::parse(lines[2]).at("status") == "ok");
    CHECK(json::parse(lines[3]).at("status") == "ok");
    for (const char* progress : {"[1/4]", "[2/4]", "[3/4]", "[4/4]"}) CHECK(o->err.find(progress) != std::string::npos);
  }
  // the same estimates whatever the number of jobs (timings aside)
  const std::vector<std::string> a = lines_of(serial.out), b = lines_of(parallel.out);
  for (std::size_t n = 0; n < a.size() && n < b.size(); ++n) {
    json ja = json::parse(a[n]), jb = json::parse(b[n]);
    ja.erase("timings_ms");
    jb.erase("timings_ms");
    CHECK(ja == jb);
  }
  require_usage_error(run_cli(quoted(image) + " --jobs -1"), "--jobs");
  require_usage_error(run_cli(quoted(image) + " --jobs many"), "--jobs");
}

TEST_CASE("on an image: the summary, the overlay of the image's size, and JSON Lines for several", "[cli][image]") {
  const std::string image = demo_image();
  const Outcome summary = run_cli(quoted(image));
  INFO(summary.err);
  REQUIRE(summary.code == 0);
  for (const char* part : {"rotation", "vanishing point 1", "principal distance", "segments", "timings"}) {
    CHECK(summary.out.find(part) != std::string::npos);
  }

  const std::string overlay = scratch("overlay.png");
  const Outcome drawn = run_cli(quoted(image) + " --overlay " + quoted(overlay));
  REQUIRE(drawn.code == 0);
  const cv::Mat picture = cv::imread(overlay);
  REQUIRE(!picture.empty());
  CHECK(picture.cols == 640);
  CHECK(picture.rows == 480);

  const Outcome batch = run_cli(quoted(image) + " " + quoted(image) + " --json");
  REQUIRE(batch.code == 0);
  const std::vector<std::string> lines = lines_of(batch.out);
  REQUIRE(lines.size() == 2);
  for (const std::string& line : lines) CHECK(json::parse(line).at("status") == "ok");
  CHECK(batch.err.find("[1/2]") != std::string::npos);
  CHECK(batch.err.find("[2/2]") != std::string::npos);

  // One unreadable image in a batch does not stop the others; it is reported
  // in its own JSON line and makes the exit code 2.
  const Outcome mixed = run_cli(quoted(image) + " " + quoted(scratch("absent.png")) + " --json");
  CHECK(mixed.code == 2);
  const std::vector<std::string> mixed_lines = lines_of(mixed.out);
  REQUIRE(mixed_lines.size() == 2);
  CHECK(json::parse(mixed_lines[0]).at("status") == "ok");
  CHECK(json::parse(mixed_lines[1]).at("status") == "unreadable");
  CHECK(mixed.err.find("does not exist") != std::string::npos);
}

TEST_CASE("a photograph's EXIF focal length is a prior of c, --no-exif ignores it, absurd ones are noted",
          "[cli][image][exif]") {
  // The demo camera: c = 608 px on 640 × 480, a 32.9 mm equivalent; EXIF says 33.
  const cv::Mat image = rotkit::legoland::demo::render_demo_scene().image;
  exif_writer::Tags tags;
  tags.focal_35mm = 33;
  tags.make = "rotkit";
  tags.model = "demo";
  const std::string with_exif = scratch("demo-exif.jpg");
  exif_writer::write_jpeg(with_exif, image, exif_writer::block(tags));
  const Outcome o = run_cli(quoted(with_exif) + " --json");
  INFO(o.err);
  REQUIRE(o.code == 0);
  const json j = json::parse(o.out);
  CHECK(j.at("principal_distance_source") == "exif+vanishing_points");
  CHECK(j.at("exif").at("focal_length_35mm") == 33.0);
  CHECK(j.at("exif").at("make") == "rotkit");
  CHECK(std::abs(j.at("exif").at("principal_distance").get<double>() - 33 / 43.266615305567875 * 800) < 1e-6);
  const double c = j.at("principal_distance").get<double>();
  CHECK(std::abs(c / 608 - 1) < 0.02);
  CHECK(j.at("principal_distance_sigma").get<double>() > 0);
  CHECK(j.at("principal_distance_sigma").get<double>() < 0.05 * c);
  REQUIRE(j.at("horizon").size() == 3);
  CHECK(j.at("horizon_sigma").size() == 2);

  const json ignored = json::parse(run_cli(quoted(with_exif) + " --json --no-exif").out);
  CHECK(ignored.at("principal_distance_source") == "vanishing_points");
  CHECK(ignored.at("exif").is_null());

  tags.focal_35mm = 10000;
  const std::string absurd = scratch("demo-absurd.jpg");
  exif_writer::write_jpeg(absurd, image, exif_writer::block(tags));
  const json noted = json::parse(run_cli(quoted(absurd) + " --json").out);
  CHECK(noted.at("principal_distance_source") == "vanishing_points");
  CHECK(noted.at("exif").at("focal_length_35mm").is_null());
  bool has_note = false;
  for (const auto& note : noted.at("notes")) has_note = has_note || note.get<std::string>().find("absurd") != std::string::npos;
  CHECK(has_note);
  const Outcome summary = run_cli(quoted(with_exif));
  CHECK(summary.out.find("EXIF prior") != std::string::npos);
  CHECK(summary.out.find("horizon") != std::string::npos);
}

TEST_CASE("images of one camera (--same-camera): one principal distance from all, with its uncertainty", "[cli][image][exif]") {
  std::string images;
  for (const int seed : {7, 11, 19, 23}) {
    const std::string path = scratch("camera-" + std::to_string(seed) + ".png");
    REQUIRE(cv::imwrite(path, rotkit::legoland::demo::render_demo_scene(640, 480, std::uint64_t(seed)).image));
    images += quoted(path) + " ";
  }
  const Outcome each = run_cli(images + "--json");
  const Outcome shared = run_cli(images + "--json --same-camera");
  INFO(shared.err);
  REQUIRE(shared.code == 0);
  const std::vector<std::string> alone = lines_of(each.out), together = lines_of(shared.out);
  REQUIRE(together.size() == 4);
  double c = 0, sigma_alone = 0;
  for (std::size_t i = 0; i < together.size(); ++i) {
    const json j = json::parse(together[i]);
    CHECK(j.at("status") == "ok");
    CHECK(j.at("principal_distance_note").get<std::string>().find("shared by the") != std::string::npos);
    if (i == 0) c = j.at("principal_distance").get<double>();
    CHECK(j.at("principal_distance").get<double>() == c);
    sigma_alone += json::parse(alone[i]).at("principal_distance_sigma").get<double>() / 4;
  }
  CHECK(std::abs(c / 608 - 1) < 0.02);  // the demo camera's c is 0.95 × 640
  const double sigma_shared = json::parse(together[0]).at("principal_distance_sigma").get<double>();
  CHECK(sigma_shared < sigma_alone);
}

TEST_CASE("a segments file below the cap keeps all its segments and says nothing of a cap", "[cli][segments]") {
  const rotkit_synthetic::Scene scene = scene_with_seed(17);
  const std::string file = write_scene(scene, "small.csv");
  const Outcome o = run_cli("--segments " + quoted(file) + " --size 640x480 --json");
  INFO(o.err);
  const json j = json::parse(o.out);
  CHECK(j.at("segment_counts").at("used") == scene.segments.size());
  CHECK(j.at("notes").empty());
}

TEST_CASE("a folder as input means the images in it, in name order", "[cli][image]") {
  const std::string folder = scratch("folder");
  std::filesystem::create_directories(folder);
  const cv::Mat a = rotkit::legoland::demo::render_demo_scene(640, 480, 5).image;
  const cv::Mat b = rotkit::legoland::demo::render_demo_scene(640, 480, 6).image;
  REQUIRE(cv::imwrite(folder + "/b.png", b));
  REQUIRE(cv::imwrite(folder + "/a.PNG", a));
  write_file(folder + "/notes.txt", "not an image\n");
  const Outcome listed = run_cli(quoted(folder + "/a.PNG") + " " + quoted(folder + "/b.png") + " --json");
  const Outcome whole = run_cli(quoted(folder) + " --json");
  INFO(whole.err);
  REQUIRE(whole.code == 0);
  const std::vector<std::string> from_folder = lines_of(whole.out), from_list = lines_of(listed.out);
  REQUIRE(from_folder.size() == 2);
  REQUIRE(from_list.size() == 2);
  for (std::size_t i = 0; i < 2; ++i) {
    const json x = json::parse(from_folder[i]), y = json::parse(from_list[i]);
    CHECK(x.at("input") == y.at("input"));
    CHECK(x.at("rotation") == y.at("rotation"));
  }
}

TEST_CASE("an image's result does not depend on the others of the run without --same-camera", "[cli][image][exif]") {
  // Three photographs of "one" camera by their EXIF (make, model and focal
  // length equal): each still estimates its own c unless told they share one.
  exif_writer::Tags tags;
  tags.focal_35mm = 33;
  tags.make = "rotkit";
  tags.model = "demo";
  std::string all;
  std::vector<std::string> paths;
  for (const int seed : {3, 4, 8}) {
    const std::string path = scratch("exif-camera-" + std::to_string(seed) + ".jpg");
    exif_writer::write_jpeg(path, rotkit::legoland::demo::render_demo_scene(640, 480, std::uint64_t(seed)).image,
                            exif_writer::block(tags));
    paths.push_back(path);
    all += quoted(path) + " ";
  }
  const std::vector<std::string> together = lines_of(run_cli(all + "--json").out);
  REQUIRE(together.size() == 3);
  for (std::size_t i = 0; i < 3; ++i) {
    const std::string& path = paths[i];
    const json alone = json::parse(run_cli(quoted(path) + " --json").out), in_run = json::parse(together[i]);
    CHECK(in_run.at("principal_distance") == alone.at("principal_distance"));
    CHECK(in_run.at("principal_distance_note") == alone.at("principal_distance_note"));
    CHECK(in_run.at("rotation") == alone.at("rotation"));
  }
}

TEST_CASE("overlays: one per image, each named on stderr, with the estimate's numbers drawn", "[cli][image]") {
  const std::string image = demo_image();
  const std::string overlay = scratch("numbers.png");
  const Outcome one = run_cli(quoted(image) + " --overlay " + quoted(overlay));
  REQUIRE(one.code == 0);
  const cv::Mat with_numbers = cv::imread(overlay);
  REQUIRE(!with_numbers.empty());
  // The caption's white box at the bottom left, where the demo shows ground.
  const cv::Vec3b corner = with_numbers.at<cv::Vec3b>(with_numbers.rows - 10, 6);
  CHECK(corner == cv::Vec3b(255, 255, 255));
  CHECK(cv::imread(image).at<cv::Vec3b>(with_numbers.rows - 10, 6) != cv::Vec3b(255, 255, 255));

  const std::string many = scratch("many.png");
  const std::string second = scratch("second.png");
  REQUIRE(cv::imwrite(second, cv::imread(image)));
  const Outcome two = run_cli(quoted(image) + " " + quoted(second) + " --overlay " + quoted(many));
  INFO(two.err);
  REQUIRE(two.code == 0);
  for (const char* name : {"many-demo.png", "many-second.png"}) {
    const std::string path = scratch(name);
    CHECK(std::filesystem::exists(path));
    CHECK(two.err.find("written to " + path) != std::string::npos);
  }
}

TEST_CASE("unreadable images: exit 2 with a one-line reason", "[cli][hostile]") {
  require_usage_error(run_cli(quoted(scratch("missing.png"))), "does not exist");
  std::filesystem::create_directories(scratch("no-images"));
  write_file(scratch("no-images/readme.txt"), "no pictures here\n");
  require_usage_error(run_cli(quoted(scratch("no-images"))), "holds no image files");

  write_file(scratch("empty.png"), "");
  require_usage_error(run_cli(quoted(scratch("empty.png"))), "is empty");

  write_file(scratch("text.png"), "this is not a picture\n");
  require_usage_error(run_cli(quoted(scratch("text.png"))), "is not an image");

  // A PNG whose header says 0×0 pixels: a valid signature and IHDR chunk
  // (CRC included), no image data.
  const unsigned char zero_png[] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n', 0, 0, 0, 13, 'I', 'H', 'D', 'R',
                                    0, 0, 0, 0, 0, 0, 0, 0, 8, 2, 0, 0, 0, 0xb4, 0xe9, 0xeb, 0x45,
                                    0, 0, 0, 0, 'I', 'E', 'N', 'D', 0xae, 0x42, 0x60, 0x82};
  write_file(scratch("zero.png"), std::string(reinterpret_cast<const char*>(zero_png), sizeof zero_png));
  // libpng's own complaint is kept off stderr: the reason is the one line.
  require_usage_error(run_cli(quoted(scratch("zero.png"))), "is not an image OpenCV can read");
}

TEST_CASE("an image without lines: exit 1 with the status message", "[cli][hostile]") {
  for (int side : {1, 64}) {
    const std::string path = scratch("flat" + std::to_string(side) + ".png");
    REQUIRE(cv::imwrite(path, cv::Mat(side, side, CV_8UC3, cv::Scalar(90, 120, 150))));
    const Outcome o = run_cli(quoted(path) + " --json");
    INFO(o.err);
    CHECK(o.code == 1);
    CHECK(lines_of(o.err).size() == 1);
    CHECK(o.err.find("no estimate") != std::string::npos);
    const json j = json::parse(o.out);
    CHECK(j.at("status") != "ok");
    CHECK(j.at("rotation").is_null());
  }
}

TEST_CASE("random segments: exit 1, status no_structure with the evidence, a scene's JSON has the evidence fields",
          "[cli][segments]") {
  std::mt19937_64 rng(77);
  const rotkit_synthetic::Scene noise = rotkit_synthetic::make_structureless(rng, 200);
  const std::string random_file = write_scene(noise, "random.csv");
  const Outcome o = run_cli("--segments " + quoted(random_file) + " --size 640x480 --principal-distance 600 --json");
  INFO(o.err);
  CHECK(o.code == 1);
  CHECK(o.err.find("NFA") != std::string::npos);
  const json none = json::parse(o.out);
  CHECK(none.at("status") == "no_structure");
  CHECK(none.at("rotation").is_null());
  CHECK(none.at("log10_nfa").get<double>() > 0);

  const rotkit_synthetic::Scene scene = scene_with_seed(12);
  const std::string file = write_scene(scene, "evidence.csv");
  const Outcome ok = run_cli("--segments " + quoted(file) + " --size " + size_of(scene) + camera_args(scene, true) + " --json");
  INFO(ok.err);
  REQUIRE(ok.code == 0);
  const json j = json::parse(ok.out);
  CHECK(j.at("log10_nfa").get<double>() <= 0);
  REQUIRE(j.at("direction_log10_nfa").size() == 3);
  REQUIRE(j.at("support").size() == 3);
  int support = 0;
  for (const json& v : j.at("support")) support += v.get<int>();
  CHECK(support == j.at("segment_counts").at("direction_1").get<int>() + j.at("segment_counts").at("direction_2").get<int>() +
                       j.at("segment_counts").at("direction_3").get<int>());
  CHECK(j.at("other_directions").is_array());
}

TEST_CASE("two buildings of equal support: exit 0, status ambiguous, the other frame among the alternatives",
          "[cli][segments]") {
  std::mt19937_64 rng(4103);
  const rotkit_synthetic::Scene scene = rotkit_synthetic::make_scene(rng, rotkit_synthetic::two_buildings(12, 12));
  REQUIRE(scene.competing_rotation);
  const std::string file = write_scene(scene, "two-buildings.csv");
  const std::string args = "--segments " + quoted(file) + " --size " + size_of(scene) + camera_args(scene, true);
  const Outcome o = run_cli(args + " --json");
  INFO(o.err);
  REQUIRE(o.code == 0);
  const json j = json::parse(o.out);
  REQUIRE(j.at("status") == "ambiguous");
  CHECK(j.at("message").get<std::string>().find("not rejected") != std::string::npos);
  REQUIRE(!j.at("alternatives").empty());
  auto rotation_of = [](const json& m) {
    Eigen::Matrix3d r;
    for (std::size_t i = 0; i < 3; ++i) {
      for (std::size_t k = 0; k < 3; ++k) r(Eigen::Index(i), Eigen::Index(k)) = m.at(i).at(k).get<double>();
    }
    return rotkit::orthonormalize<double>(r);
  };
  std::vector<rotkit::Rotationd> frames{rotation_of(j.at("rotation"))};
  for (const json& a : j.at("alternatives")) {
    CHECK(a.at("log10_ratio").get<double>() <= 0);
    CHECK(a.at("rotation_covariance").size() == 3);
    CHECK(a.at("support").size() == 3);
    CHECK(a.at("log10_nfa").get<double>() <= 0);
    frames.push_back(rotation_of(a.at("rotation")));
  }
  for (const rotkit::Rotationd& truth : {scene.rotation, *scene.competing_rotation}) {
    double nearest = 180;
    for (const rotkit::Rotationd& f : frames) nearest = std::min(nearest, rotkit_synthetic::frame_error_deg(f, truth));
    CHECK(nearest < 1);
  }
  const Outcome text = run_cli(args);
  CHECK(text.code == 0);
  CHECK(text.out.find("status              ambiguous") != std::string::npos);
  CHECK(text.out.find("alternative 1") != std::string::npos);
}

TEST_CASE("the command line chooses the detector, the refit and the working size, its JSON has the covariances",
          "[cli][image]") {
  const std::string image = demo_image();
  const Outcome refit = run_cli(quoted(image) + " --json");
  const Outcome raw = run_cli(quoted(image) + " --json --no-refine");
  const Outcome ed = run_cli(quoted(image) + " --json --detector edlines");
  const Outcome small = run_cli(quoted(image) + " --json --max-working-pixels 153600");  // half of 640 × 480
  for (const Outcome* o : {&refit, &raw, &ed, &small}) REQUIRE(o->code == 0);
  const json a = json::parse(refit.out), b = json::parse(raw.out), c = json::parse(ed.out), d = json::parse(small.out);
  // one covariance (or null) per segment, [c_ss, c_se, c_ee], positive semi-definite
  for (const json* j : {&a, &b, &c, &d}) REQUIRE(j->at("segment_covariances").size() == j->at("segments").size());
  int with = 0;
  for (const json& cov : a.at("segment_covariances")) {
    if (cov.is_null()) continue;
    ++with;
    CHECK(cov[0].get<double>() > 0);
    CHECK(cov[1].get<double>() * cov[1].get<double>() <= cov[0].get<double>() * cov[2].get<double>());
  }
  CHECK(with > int(a.at("segments").size()) * 8 / 10);
  for (const json& cov : b.at("segment_covariances")) CHECK(cov.is_null());
  CHECK(a.at("segments_source").get<std::string>().find("refitted") != std::string::npos);
  CHECK(b.at("segments_source").get<std::string>().find("refitted") == std::string::npos);
  CHECK(c.at("segments_source").get<std::string>().find("EDLines") != std::string::npos);
  // at half the pixels the segments are still in the image's own
  // pixels, and the rotation is the same within a degree
  double max_x = 0;
  for (const json& s : d.at("segments")) max_x = std::max({max_x, s[0].get<double>(), s[2].get<double>()});
  CHECK(max_x > 400);
  CHECK(max_x < 640);
  const auto rotation = [](const json& j) {
    Eigen::Matrix3d m;
    for (int r = 0; r < 3; ++r) {
      for (int k = 0; k < 3; ++k) m(r, k) = j.at("rotation")[std::size_t(r)][std::size_t(k)].get<double>();
    }
    return rotkit::Rotationd::from_matrix(rotkit::orthonormalize<double>(m).as_matrix());
  };
  CHECK(rotkit::FiniteGroup<double>::octahedral().distance(rotation(a), rotation(d)) < rotkit::kDegree);
  // --join: the refitted pieces of one edge joined (fewer segments, the
  // same rotation within a degree); it needs the refit
  const Outcome joined = run_cli(quoted(image) + " --json --join");
  REQUIRE(joined.code == 0);
  const json e = json::parse(joined.out);
  CHECK(e.at("segments_source").get<std::string>().find("pieces joined") != std::string::npos);
  CHECK(a.at("segments_source").get<std::string>().find("joined") == std::string::npos);
  // some joined line covers two or more of the unjoined run's segments
  // (both endpoints within 1.5 px of it and inside its extent)
  const auto covers = [](const json& line, const json& piece) {
    const Eigen::Vector2d p(line[0].get<double>(), line[1].get<double>()), q(line[2].get<double>(), line[3].get<double>());
    const Eigen::Vector2d d = (q - p).normalized();
    for (int k : {0, 2}) {
      const Eigen::Vector2d x(piece[std::size_t(k)].get<double>(), piece[std::size_t(k + 1)].get<double>());
      const double along = d.dot(x - p), across = std::abs(d.x() * (x - p).y() - d.y() * (x - p).x());
      if (across > 1.5 || along < -1.5 || along > (q - p).norm() + 1.5) return false;
    }
    return true;
  };
  int joined_lines = 0;
  for (const json& line : e.at("segments")) {
    int pieces = 0;
    for (const json& piece : a.at("segments")) pieces += covers(line, piece) ? 1 : 0;
    joined_lines += pieces >= 2 ? 1 : 0;
  }
  CHECK(joined_lines >= 1);
  CHECK(rotkit::FiniteGroup<double>::octahedral().distance(rotation(a), rotation(e)) < rotkit::kDegree);
  require_usage_error(run_cli(quoted(image) + " --join --no-refine"), "--join needs the refit");
  require_usage_error(run_cli(quoted(image) + " --detector hough"), "unknown detector 'hough'");
  require_usage_error(run_cli(quoted(image) + " --max-working-pixels 10"), "--max-working-pixels");
}

TEST_CASE("LSD's minimum segment length is set by --min-length", "[cli][image]") {
  const std::string image = demo_image();
  const Outcome at20 = run_cli(quoted(image) + " --json");
  const Outcome at60 = run_cli(quoted(image) + " --json --min-length 60");
  REQUIRE(at20.code == 0);
  REQUIRE(at60.code == 0);
  const json a = json::parse(at20.out), b = json::parse(at60.out);
  CHECK(b.at("segments").size() < a.at("segments").size());
  for (const json& s : b.at("segments")) {
    CHECK(std::hypot(s[2].get<double>() - s[0].get<double>(), s[3].get<double>() - s[1].get<double>()) >= 60);
  }
  CHECK(b.at("segments_source").get<std::string>().find("60") != std::string::npos);
  require_usage_error(run_cli(quoted(image) + " --min-length -1"), "--min-length");
}

TEST_CASE("malformed segments files: exit 2 naming the line", "[cli][hostile]") {
  const auto check_file = [](const std::string& name, const std::string& text, const std::string& reason) {
    write_file(scratch(name), text);
    INFO(name);
    require_usage_error(run_cli("--segments " + quoted(scratch(name)) + " --size 640x480"), reason);
  };
  check_file("bad_number.csv", "1,2,3,4\n# fine so far\n5,6,seven,8\n", "line 3: field 3 'seven' is not a number");
  check_file("nan.csv", "1,2,3,4\nnan,2,3,4\n", "line 2: field 1 'nan' is not finite");
  check_file("inf.csv", "1,2,3,4\n1,2,-inf,4\n", "line 2: field 3 '-inf' is not finite");
  check_file("garbage.csv", "1,2,3,4\n10,20,30,40xyz\n", "line 2: field 4");
  check_file("five.csv", "1,2,3,4,5\n", "line 1: expected 4 comma-separated numbers");
  check_file("three.csv", "1,2,3\n", "line 1: expected 4");
  check_file("huge.csv", "1,2,3,4\n1e300,2,3,4\n", "line 2: field 1 '1e300' is beyond");
  check_file("comments.csv", "# nothing here\n\n   \n# at all\n", "holds no segments");
  check_file("empty.csv", "", "is empty");
  check_file("binary.csv", std::string("\x00\x01\x02\xff\xfe", 5), "line 1");
  require_usage_error(run_cli("--segments " + quoted(scratch("absent.csv")) + " --size 640x480"), "does not exist");
}

TEST_CASE("bad arguments: exit 2 with a one-line reason", "[cli][hostile]") {
  const rotkit_synthetic::Scene scene = scene_with_seed(31);
  const std::string file = write_scene(scene, "args.csv");
  const std::string seg = "--segments " + quoted(file);
  require_usage_error(run_cli(seg), "needs --size");
  require_usage_error(run_cli(seg + " --size 20000x20000"), "larger than 16384");
  require_usage_error(run_cli(seg + " --size abc"), "is not WxH");
  require_usage_error(run_cli(seg + " --size 0x480"), "positive whole numbers");
  require_usage_error(run_cli(seg + " --size 640.5x480"), "positive whole numbers");
  require_usage_error(run_cli(seg + " --size 640x480 --principal-distance -5"), "--principal-distance");
  require_usage_error(run_cli(seg + " --size 640x480 --principal-distance nan"), "--principal-distance");
  require_usage_error(run_cli(seg + " --size 640x480 --principal-distance inf"), "--principal-distance");
  require_usage_error(run_cli(seg + " --size 640x480 --principal-point 1"), "--principal-point");
  require_usage_error(run_cli(seg + " --size 640x480 --method hough"), "unknown method 'hough'");
  require_usage_error(run_cli(seg + " --size 640x480 --jobs 0"), "--jobs must be at least 1");
  require_usage_error(run_cli(seg + " --size 640x480 --frobnicate"), "frobnicate");
  require_usage_error(run_cli(quoted(demo_image()) + " " + seg + " --size 320x240"), "differs from the image's 640x480");
}

TEST_CASE("a million segments: the longest are kept, both methods finish in bounded memory", "[cli][hostile][large]") {
  // The scene's segments are long; a million short ones (3–15 px) bury them.
  // Keeping the longest up to the documented cap keeps the scene, so the
  // answer is still right, and says what was dropped.
  const rotkit_synthetic::Scene scene = scene_with_seed(41);
  const std::string path = scratch("million.csv");
  {
    std::mt19937_64 rng(42);
    std::uniform_real_distribution<double> x(0, 639), y(0, 479), len(3, 15), angle(0, 6.283185307179586);
    std::FILE* f = std::fopen(path.c_str(), "w");
    REQUIRE(f != nullptr);
    const std::size_t n = 1000000;
    std::size_t next_scene = 0;
    for (std::size_t i = 0; i < n; ++i) {
      if (i % (n / scene.segments.size()) == 0 && next_scene < scene.segments.size()) {
        const auto& s = scene.segments[next_scene++];
        std::fprintf(f, "%.4f,%.4f,%.4f,%.4f\n", s.start.x(), s.start.y(), s.end.x(), s.end.y());
        continue;
      }
      const double x0 = x(rng), y0 = y(rng), l = len(rng), a = angle(rng);
      std::fprintf(f, "%.3f,%.3f,%.3f,%.3f\n", x0, y0, x0 + l * std::cos(a), y0 + l * std::sin(a));
    }
    REQUIRE(next_scene == scene.segments.size());
    std::fclose(f);
  }
  for (const std::string method : {"grouping", "sphere"}) {
    const Outcome o = run_cli("--segments " + quoted(path) + " --size 640x480" + camera_args(scene, true) +
                              " --method " + method + " --json");
    INFO(method << ": " << o.err);
    REQUIRE(o.code == 0);
    const json j = json::parse(o.out);
    CHECK(j.at("segment_counts").at("read").get<std::size_t>() == 1000000);
    CHECK(j.at("segment_counts").at("used").get<std::size_t>() == 20000);
    REQUIRE(j.at("notes").size() >= 1);
    CHECK(j.at("notes").at(0).get<std::string>().find("kept the 20000 longest of 1000000") != std::string::npos);
    CHECK(error_deg(rotation_of(j.at("rotation")), scene.rotation) < 0.5);
    // Bounded memory: the file is ~30 MB of text; the program holds only
    // the kept segments (~70 MB peak measured). Under AddressSanitizer the
    // quarantine of freed blocks (256 MB by default) comes on top.
    CHECK(o.peak_rss_kb < kPeakRssBoundMb * 1024);
    WARN(method << ": " << o.seconds << " s, peak RSS " << o.peak_rss_kb / 1024 << " MB");
  }
}

TEST_CASE("with --calibration the segments are undistorted, and c and the principal point not given",
          "[cli][calibration]") {
  const rotkit::legoland::demo::DemoScene scene = rotkit::legoland::demo::render_demo_scene();
  const rotkit::legoland::CameraCalibration lens = rotkit_lens_test::barrel(scene.io);
  const std::string image = scratch("lens.png"), calibration = scratch("lens.yml");
  REQUIRE(cv::imwrite(image, rotkit_lens_test::through_lens(scene.image, lens)));
  {
    cv::FileStorage fs(calibration, cv::FileStorage::WRITE);
    fs << "camera_matrix" << cv::Mat(lens.camera_matrix) << "distortion_coefficients"
       << cv::Mat(lens.distortion_coefficients);
  }
  const std::string overlay = scratch("lens-overlay.png");
  const Outcome o = run_cli(quoted(image) + " --json --calibration " + quoted(calibration) + " --overlay " + quoted(overlay));
  REQUIRE(o.code == 0);
  const json j = json::parse(o.out);
  CHECK(j.at("distortion_source") == "calibration");
  CHECK(j.at("distortion").is_null());
  CHECK(j.at("principal_distance_source") == "given");
  CHECK(j.at("principal_distance").get<double>() == scene.io.principal_distance);
  CHECK(j.at("segments_source").get<std::string>().find("undistorted by the calibration") != std::string::npos);
  CHECK(error_deg(rotation_of(j.at("rotation")), scene.rotation) < 0.3);
  CHECK(std::filesystem::file_size(overlay) > 1000);
  // the same camera taken for a pinhole: the lens bends the rotation
  const std::string camera = " --json --principal-distance " + std::to_string(scene.io.principal_distance) +
                             " --principal-point " + std::to_string(scene.io.principal_point.x()) + "," +
                             std::to_string(scene.io.principal_point.y());
  const Outcome bent = run_cli(quoted(image) + camera + " --no-distortion");
  REQUIRE(bent.code == 0);
  const json b = json::parse(bent.out);
  CHECK(b.at("distortion_source") == "none");
  CHECK(b.at("distortion").get<double>() == 0);
  const double bent_error = error_deg(rotation_of(b.at("rotation")), scene.rotation);
  CHECK(bent_error > 1.0);
  // without a calibration the division model's κ, from the lines, undoes most of the bending
  const Outcome found = run_cli(quoted(image) + camera);
  REQUIRE(found.code == 0);
  const json f = json::parse(found.out);
  CHECK(f.at("distortion_source") == "estimated");
  CHECK(f.at("distortion").get<double>() < -0.05);
  CHECK(f.at("distortion_sigma").get<double>() > 0);
  const double found_error = error_deg(rotation_of(f.at("rotation")), scene.rotation);
  CHECK(found_error < bent_error / 2);
  WARN("the barrel lens taken for a pinhole: " << bent_error << " deg; with kappa " << f.at("distortion").get<double>()
                                               << " from the lines: " << found_error << " deg");
  // what does not go with it, and a calibration that is not one
  require_usage_error(run_cli(quoted(image) + " --calibration " + quoted(calibration) + " --principal-distance 600"),
                      "--calibration gives the principal distance");
  require_usage_error(run_cli(quoted(image) + " --fisheye"), "--fisheye says which model");
  // the lens's κ: given, refused, contradicted, or doubled by a calibration
  const Outcome given = run_cli(quoted(image) + camera + " --distortion -0.1");
  REQUIRE(given.code == 0);
  CHECK(json::parse(given.out).at("distortion_source") == "given");
  CHECK(json::parse(given.out).at("distortion").get<double>() == -0.1);
  require_usage_error(run_cli(quoted(image) + " --distortion 1.5"), "--distortion must be a finite κ");
  require_usage_error(run_cli(quoted(image) + " --distortion -0.1 --no-distortion"), "contradict");
  require_usage_error(run_cli(quoted(image) + " --calibration " + quoted(calibration) + " --distortion -0.1"),
                      "--calibration gives the lens's distortion");
  require_usage_error(run_cli("--demo --calibration " + quoted(calibration)), "the demo renders its own pinhole camera");
  require_usage_error(run_cli(quoted(image) + " --calibration " + quoted(scratch("no-such.yml"))), "is not a file");
  require_usage_error(run_cli(quoted(image) + " --calibration " + quoted(calibration) + " --fisheye"),
                      "fisheye model takes 4");
}

TEST_CASE("with --upright the upright picture is written and its homography is in the JSON", "[cli][upright]") {
  const std::string out = scratch("upright.png");
  const Outcome o = run_cli(quoted(demo_image()) + " --json --upright " + quoted(out) + " --upright-crop valid");
  REQUIRE(o.code == 0);
  const json j = json::parse(o.out);
  REQUIRE(j.at("upright").is_object());
  CHECK(j.at("upright").at("mode") == "vertical");
  CHECK(j.at("upright").at("crop") == "valid");
  CHECK(j.at("upright").at("path") == out);
  REQUIRE(j.at("upright").at("homography").size() == 3);
  const cv::Mat picture = cv::imread(out);
  REQUIRE_FALSE(picture.empty());
  CHECK(picture.cols == j.at("upright").at("size")[0].get<int>());
  CHECK(picture.rows == j.at("upright").at("size")[1].get<int>());
  // the text output says where it went; level is a mode too
  const Outcome text = run_cli(quoted(demo_image()) + " --upright " + quoted(out) + " --upright-mode level");
  REQUIRE(text.code == 0);
  CHECK(text.out.find("upright             written to " + out) != std::string::npos);
  require_usage_error(run_cli(quoted(demo_image()) + " --upright " + quoted(out) + " --upright-mode tilted"),
                      "unknown upright mode");
  require_usage_error(run_cli(quoted(demo_image()) + " --upright " + quoted(out) + " --upright-crop some"),
                      "unknown upright crop");
  require_usage_error(run_cli("--segments " + quoted(scratch("none.txt")) + " --size 640x480 --upright " + quoted(out)),
                      "--upright needs an image");
}

TEST_CASE("the gravity option is fused with the estimate's vertical and said in the JSON and the summary, a bad vector is a usage error",
          "[cli][gravity]") {
  const rotkit_synthetic::Scene scene = scene_with_seed(41, 4, 10);
  const std::string file = write_scene(scene, "gravity.csv");
  const std::string base = "--segments " + quoted(file) + " --size " + size_of(scene) + camera_args(scene, true);
  // gravity along the truth's second column, exactly, at 0.5°
  const Eigen::Vector3d up = scene.rotation.as_matrix().col(1);
  char vector[128];
  std::snprintf(vector, sizeof vector, " --gravity %.12f,%.12f,%.12f,0.5", -up.x(), -up.y(), -up.z());
  const Outcome lines = run_cli(base + " --json"), fused = run_cli(base + vector + " --json");
  REQUIRE(lines.code == 0);
  REQUIRE(fused.code == 0);
  const json a = json::parse(lines.out), b = json::parse(fused.out);
  CHECK(a.at("gravity").is_null());
  const json& g = b.at("gravity");
  CHECK(g.at("applied") == true);
  CHECK(g.at("chi2").get<double>() < 13.8);
  const int column = g.at("column").get<int>();
  REQUIRE(column >= 1);
  REQUIRE(column <= 3);
  auto vertical_error = [&](const json& j) {
    const Eigen::Vector3d v = rotation_of(j.at("rotation")).as_matrix().col(column - 1);
    return std::acos(std::min(1.0, std::abs(v.dot(up))));
  };
  CHECK(vertical_error(b) < vertical_error(a));
  CHECK(vertical_error(b) < 0.5 * rotkit::kDegree);
  const Outcome text = run_cli(base + vector);
  REQUIRE(text.code == 0);
  CHECK(text.out.find("  gravity             column ") != std::string::npos);
  require_usage_error(run_cli(base + " --gravity 0,0,0"), "zero vector");
  require_usage_error(run_cli(base + " --gravity 0,1"), "is not GX,GY,GZ");
  require_usage_error(run_cli(base + " --gravity 0,1,0,-2"), "SIGMA_DEG must be positive");
  require_usage_error(run_cli(base + " --gravity 0,nan,1"), "--gravity component");
}

namespace {

/// The demo scene seen by a camera turning 2° over `frames` frames about a
/// fixed axis, and each frame's truth.
std::vector<rotkit::legoland::demo::DemoScene> turning_demo(int frames) {
  std::vector<rotkit::legoland::demo::DemoScene> out;
  const Eigen::Vector3d axis = Eigen::Vector3d(0.2, 1, 0.1).normalized();
  for (int t = 0; t < frames; ++t) {
    const double angle = 2 * rotkit::kDegree * t / (frames - 1);
    out.push_back(rotkit::legoland::demo::render_demo_scene(640, 480, 7, rotkit::Rotationd::from_axis_angle(axis, angle)));
  }
  return out;
}

/// Each line of a sequence's JSON Lines output against its frame's truth,
/// in the first frame's columns (no modulo: a relabelled frame fails).
void check_sequence_records(const std::string& out, const std::vector<rotkit::legoland::demo::DemoScene>& truth) {
  const std::vector<std::string> lines = lines_of(out);
  REQUIRE(lines.size() == truth.size());
  rotkit::Rotationd columns;
  for (std::size_t t = 0; t < lines.size(); ++t) {
    INFO("frame " << t);
    const json j = json::parse(lines[t]);
    CHECK(j.at("frame").get<std::size_t>() == t);
    const std::string status = j.at("track").at("status");
    CHECK(status == (t == 0 ? "reacquired" : "tracked"));
    CHECK(j.at("track").at("rate_deg").size() == 3);
    const rotkit::Rotationd r = rotation_of(j.at("rotation"));
    if (t == 0) {
      const Eigen::Matrix3d m = (truth[0].rotation.inverse() * r).as_matrix();
      columns = rotkit::Rotationd::from_matrix(m.array().round().matrix());
    }
    CHECK((truth[t].rotation * columns).angle_to(r) < 0.5 * rotkit::kDegree);
    CHECK(j.at("labels").size() == j.at("segments").size());
  }
}

}  // namespace

TEST_CASE("the sequence option tracks a video file and a folder of frames, one JSON line per frame in the first frame's columns",
          "[cli][sequence]") {
  const auto frames = turning_demo(8);
  const std::string c = " --principal-distance " + std::to_string(frames[0].io.principal_distance);
  // a video OpenCV writes itself (its built-in MJPEG in AVI)
  const std::string video = scratch("turning.avi");
  {
    cv::VideoWriter writer(video, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 10, cv::Size(640, 480));
    REQUIRE(writer.isOpened());
    for (const auto& f : frames) writer.write(f.image);
  }
  const Outcome from_video = run_cli("--sequence " + quoted(video) + c + " --json");
  INFO(from_video.err);
  REQUIRE(from_video.code == 0);
  check_sequence_records(from_video.out, frames);
  // a folder, in name order, with gravity for every frame from an IMU file
  const std::string folder = scratch("turning_frames");
  std::filesystem::create_directories(folder);
  std::string imu = "frame,gx,gy,gz,ax,ay,az\n";
  for (std::size_t t = 0; t < frames.size(); ++t) {
    char name[32];
    std::snprintf(name, sizeof name, "/frame_%03zu.png", t);
    REQUIRE(cv::imwrite(folder + name, frames[t].image));
    const Eigen::Vector3d up = frames[t].rotation.as_matrix().col(2);  // the world's up, in the camera
    char line[160];
    std::snprintf(line, sizeof line, "%zu,,,,%.9f,%.9f,%.9f\n", t, -up.x(), -up.y(), -up.z());
    imu += line;
  }
  const std::string imu_file = scratch("turning_imu.csv");
  write_file(imu_file, imu);
  const Outcome from_folder = run_cli("--sequence " + quoted(folder) + c + " --imu " + quoted(imu_file) + " --json");
  INFO(from_folder.err);
  REQUIRE(from_folder.code == 0);
  check_sequence_records(from_folder.out, frames);
  for (const std::string& line : lines_of(from_folder.out)) CHECK(json::parse(line).at("gravity").at("applied") == true);
  // the text: one line per frame
  const Outcome text = run_cli("--sequence " + quoted(folder) + c);
  REQUIRE(text.code == 0);
  CHECK(lines_of(text.out).size() == frames.size());
  CHECK(text.out.find("frame 7  tracked") != std::string::npos);
  // bad input: exit 2 with the reason
  require_usage_error(run_cli("--sequence " + quoted(scratch("no_such_video.avi"))), "does not exist");
  require_usage_error(run_cli("--sequence " + quoted(folder) + " " + quoted(demo_image())), "give no IMAGE");
  write_file(scratch("bad_imu.csv"), "0,1,2\n");
  require_usage_error(run_cli("--sequence " + quoted(folder) + " --imu " + quoted(scratch("bad_imu.csv"))),
                      "needs frame, gx, gy, gz, ax, ay, az");
  write_file(scratch("not_a_video.avi"), "not a video at all");
  require_usage_error(run_cli("--sequence " + quoted(scratch("not_a_video.avi"))), "neither a folder nor a video FFmpeg");
}
