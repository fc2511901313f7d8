// vrc-render: renders a JSON scene to an EXR (plus an 8-bit sRGB PNG beside it) through the C API.
//
//   vrc-render SCENE.json -o OUT.exr [--integrator pt|rc|pm] [--spp N] [--seed S] [--device D]
//              [--size WxH | --width W --height H] [--exposure E]
//              [--max-scatter K] [--max-depth D] [--stats STATS.json] [--list-devices] [--quiet]
//              [--plan] [--plan-json PLAN.json] [--force EFFECT=on|off ...] [--option NAME=VALUE ...]
//              [--target-error E] [--time-limit S] [--preview-every S]
//   vrc-render --options [--integrator pt|rc|pm]   (the integrator's renderer options, from the library's table)
//
// With --plan or --plan-json and no -o, it prints / writes the effects plan and renders nothing.
//
// Every failure prints exactly one line, "vrc-render: <message>", on stderr and exits with status 1
// (with --verbose, a device build log may follow that line). Likely mistakes that still render (a
// field of view that looks like radians, an image that is all 0) print "vrc-render: warning: ...".
#include <vrc.h>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <chrono>
#include <climits>
#include <csignal>
#include <cstdio>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <map>
#include <string>
#include <vector>

namespace {

constexpr const char* kProgram = "vrc-render";

// A failure to report: `message` is the one line printed; `detail` (a device build log, say) is
// printed after it only with --verbose.
struct Failure {
  std::string message;
  std::string detail;
};

[[noreturn]] void fail(const std::string& message) { throw Failure{message, ""}; }

// Turns the calling thread's pending vrc error into a Failure.
[[noreturn]] void fail_vrc(VRCDevice device, const char* what) {
  const char* message = nullptr;
  const VRCError code = vrcGetError(device, &message);
  std::string text = message && *message ? std::string(message) : std::string();
  // The library's messages start with the C function that failed ("vrcSceneLoadFileFrame: ..."),
  // which the user of the command line never called.
  if (text.rfind("vrc", 0) == 0) {
    size_t i = 3;
    while (i < text.size() && (std::isalnum(static_cast<unsigned char>(text[i])) || text[i] == '_')) ++i;
    if (i > 3 && text.compare(i, 2, ": ") == 0) text.erase(0, i + 2);
  }
  if (text.empty())
    text = std::string(what) + " failed" + (code != VRC_ERROR_NONE ? " (error " + std::to_string(code) + ")" : "");
  Failure f;
  const size_t eol = text.find('\n');
  f.message = text.substr(0, eol);
  if (eol != std::string::npos && code == VRC_ERROR_DEVICE) f.detail = text.substr(eol + 1);
  throw f;
}

void check(VRCError err, VRCDevice device, const char* what) {
  if (err != VRC_ERROR_NONE) fail_vrc(device, what);
}

bool ends_with_nocase(const std::string& s, const std::string& suffix) {
  if (s.size() < suffix.size()) return false;
  return std::equal(suffix.rbegin(), suffix.rend(), s.rbegin(),
                    [](char a, char b) { return std::tolower(static_cast<unsigned char>(a)) ==
                                                std::tolower(static_cast<unsigned char>(b)); });
}

// Fails early (before a long render) when the folder a file goes into does not exist.
void check_writable_folder(const std::string& path) {
  namespace fs = std::filesystem;
  const fs::path parent = fs::path(path).parent_path();
  std::error_code ec;
  if (!parent.empty() && !fs::is_directory(parent, ec))
    fail("cannot write '" + path + "': folder '" + parent.string() + "' does not exist");
}

// "12.3k", "4.56M": a rate in the summary line.
std::string si(double v) {
  const char* suffix = "";
  if (v >= 1e9) { v /= 1e9; suffix = "G"; }
  else if (v >= 1e6) { v /= 1e6; suffix = "M"; }
  else if (v >= 1e3) { v /= 1e3; suffix = "k"; }
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.3g%s", v, suffix);
  return buf;
}

// The handles of one run, released in reverse order of creation.
struct Handles {
  VRCDevice device = nullptr;
  VRCScene scene = nullptr;
  VRCRenderer renderer = nullptr;
  Handles() = default;
  Handles(const Handles&) = delete;
  Handles& operator=(const Handles&) = delete;
  ~Handles() {
    if (renderer) vrcReleaseRenderer(renderer);
    if (scene) vrcReleaseScene(scene);
    if (device) vrcReleaseDevice(device);
  }
};

// Ctrl-C asks the renderer to stop through the progress function; a second one kills as usual.
volatile std::sig_atomic_t g_interrupted = 0;
extern "C" void on_sigint(int) {
  g_interrupted = 1;
  std::signal(SIGINT, SIG_DFL);
}

// A progress bar on stderr, redrawn in place with '\r' (only when stderr is a terminal). The
// callback may come from any thread, so drawing is serialised.
class ProgressBar {
 public:
  ProgressBar() : start_(std::chrono::steady_clock::now()) {}
  void enable(bool on) {
    enabled_ = on;
    start_ = std::chrono::steady_clock::now();
  }

  static bool callback(void* user, double progress) {
    static_cast<ProgressBar*>(user)->update(progress);
    return g_interrupted == 0;
  }

  void update(double progress) {
    if (!enabled_) return;
    std::lock_guard<std::mutex> lock(mutex_);
    progress = std::min(1.0, std::max(0.0, progress));
    const int percent = static_cast<int>(progress * 100.0);
    const auto now = std::chrono::steady_clock::now();
    if (drawn_ && percent == last_percent_ && now - last_draw_ < std::chrono::milliseconds(250)) return;
    last_percent_ = percent;
    last_draw_ = now;
    constexpr int kWidth = 40;
    const int filled = static_cast<int>(progress * kWidth);
    std::string bar(static_cast<size_t>(filled), '#');
    bar.append(static_cast<size_t>(kWidth - filled), '.');
    const double elapsed = std::chrono::duration<double>(now - start_).count();
    // The time left at the rate so far (the renderers report progress in proportion to their work).
    char eta[32] = "";
    if (progress >= 0.01 && progress < 1.0 && elapsed >= 0.5)
      std::snprintf(eta, sizeof eta, ", ETA %6.1f s", elapsed * (1.0 - progress) / progress);
    char estimate[64] = "";
    if (passes_ > 0)
      std::snprintf(estimate, sizeof estimate, estimate_ >= 0 ? ", pass %d, relMSE ~%.2e" : ", pass %d", passes_,
                    estimate_);
    std::fprintf(stderr, "\r[%s] %3d%% %6.1f s%s%s\033[K", bar.c_str(), percent, elapsed, eta, estimate);
    std::fflush(stderr);
    drawn_ = true;
  }

  // A progressive render's passes so far and error estimate (-1: none yet), shown after the bar.
  void set_estimate(int passes, double estimate) {
    std::lock_guard<std::mutex> lock(mutex_);
    passes_ = passes;
    estimate_ = estimate;
  }

  // After a successful render: a full bar and the newline that ends it.
  void finish() {
    if (!enabled_) return;
    update(1.0);
    std::lock_guard<std::mutex> lock(mutex_);
    std::fputc('\n', stderr);
    drawn_ = false;
  }

  // Before an error message: wipe the bar so the message is the only line.
  void erase() {
    if (!enabled_) return;
    std::lock_guard<std::mutex> lock(mutex_);
    if (drawn_) std::fputs("\r\033[K", stderr);
    drawn_ = false;
  }

 private:
  bool enabled_ = false;
  std::mutex mutex_;
  std::chrono::steady_clock::time_point start_, last_draw_;
  int last_percent_ = -1;
  bool drawn_ = false;
  int passes_ = 0;
  double estimate_ = -1;
};

// After each pass of a progressive render: the estimate onto the progress line and, every
// --preview-every seconds, the image so far to the output path.
struct PassWatcher {
  ProgressBar* progress = nullptr;
  std::string preview_path;
  double preview_every = 0;  // seconds; 0: no previews
  std::chrono::steady_clock::time_point last_preview = std::chrono::steady_clock::now();

  static bool callback(void* user, int pass, double estimate, const float* rgb, int width, int height) {
    auto* w = static_cast<PassWatcher*>(user);
    w->progress->set_estimate(pass + 1, estimate);
    const auto now = std::chrono::steady_clock::now();
    if (w->preview_every > 0 && std::chrono::duration<double>(now - w->last_preview).count() >= w->preview_every) {
      // A failed preview is not worth the render: the final write reports the folder's problem.
      if (vrcWriteImage(w->preview_path.c_str(), rgb, width, height) != VRC_ERROR_NONE) vrcGetError(nullptr, nullptr);
      w->last_preview = now;
    }
    return g_interrupted == 0;
  }
};

struct Args {
  std::string scene, output, integrator = "pt", device, stats, frames;
  int spp = 0, seed = 0, max_scatter = 0, max_depth = 0;
  bool spp_set = false, seed_set = false, max_scatter_set = false, max_depth_set = false;
  int width = 0, height = 0;                     // 0: the scene's
  std::string size;                              // --size WxH
  double exposure = 0.0;                         // the PNG's, in stops
  // The command-line flags that set an integrator's option: flag -> option name.
  std::vector<std::pair<std::string, std::string>> option_flags;
  bool list_devices = false, list_options = false, quiet = false, verbose = false;
  // Integrator options passed through by name, only when given on the command line.
  std::map<std::string, double> float_options;   // renderer name -> value
  std::map<std::string, int> int_options;
  std::string metric;                            // rc: "first" | "second"
  std::string debug_records, debug_heatmap;      // rc debug views
  std::vector<std::string> generic_options;      // --option NAME=VALUE
  bool plan = false;                             // print the effects plan
  std::string plan_json;                         // write it as JSON here
  std::vector<std::string> forces;               // --force EFFECT=on|off
  double target_error = 0, time_limit = 0, preview_every = 0;  // 0: off
  bool target_error_set = false, time_limit_set = false, preview_every_set = false;
};

// --target-error, --time-limit, --preview-every: a finite number >= 0 (the library checks its own
// upper bounds).
void check_nonnegative(const char* flag, double value, const char* what) {
  if (!std::isfinite(value) || value < 0) {
    char shown[64];
    std::snprintf(shown, sizeof shown, "%g", value);
    fail(std::string(flag) + " must be " + what + " >= 0 (0: off), got " + shown);
  }
}

// The renderer options of an integrator, from the library's table (vrcGetIntegratorOption).
std::vector<VRCOptionInfo> option_table(const std::string& integrator) {
  const int n = vrcGetIntegratorOptionCount(integrator.c_str());
  if (n < 0) fail_vrc(nullptr, "listing the renderer options");
  std::vector<VRCOptionInfo> table(static_cast<size_t>(n));
  for (int i = 0; i < n; ++i)
    check(vrcGetIntegratorOption(integrator.c_str(), i, &table[size_t(i)]), nullptr, "reading a renderer option");
  return table;
}

std::string option_value(const VRCOptionInfo& o, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, o.type == VRC_OPTION_INT ? "%.0f" : "%g", v);
  return buf;
}

int list_options(const std::string& integrator) {
  const std::vector<VRCOptionInfo> table = option_table(integrator);  // before any output: it may fail
  std::printf("%-26s %-5s %-10s %-26s %s\n", "option", "type", "default", "range", "meaning");
  for (const VRCOptionInfo& o : table) {
    const std::string range = "[" + option_value(o, o.min_value) + ", " + option_value(o, o.max_value) + "]";
    std::printf("%-26s %-5s %-10s %-26s %s\n", o.name, o.type == VRC_OPTION_INT ? "int" : "float",
                option_value(o, o.default_value).c_str(), range.c_str(), o.description);
  }
  return 0;
}

// --help's footer: every integrator's options with their defaults.
std::string options_footer() {
  std::string text = "Renderer options (--option NAME=VALUE; --options --integrator I lists ranges and meanings):";
  for (const char* integrator : {"pt", "rc", "pm"}) {
    const int n = vrcGetIntegratorOptionCount(integrator);
    std::string line = std::string("\n  ") + integrator + ":";
    for (int i = 0; i < n; ++i) {
      VRCOptionInfo o;
      if (vrcGetIntegratorOption(integrator, i, &o) != VRC_ERROR_NONE) continue;
      const std::string item = std::string(" ") + o.name + "=" + option_value(o, o.default_value);
      if (line.size() - line.rfind('\n') + item.size() > 100) line += "\n     ";
      line += item;
    }
    text += line;
  }
  vrcGetError(nullptr, nullptr);  // nothing may stay pending from the listing
  return text;
}

int list_devices() {
  const int n = vrcGetDeviceCount();
  if (n < 0) fail_vrc(nullptr, "listing devices");
  if (n == 0) fail("no OpenCL devices found (is an ICD such as pocl-opencl-icd installed?)");
  for (int i = 0; i < n; ++i) {
    char buf[512];
    check(vrcGetDeviceDescription(i, buf, sizeof buf), nullptr, "describing a device");
    std::printf("%s\n", buf);
  }
  return 0;
}

// Frame f's file: the path's own %d conversion, or _%04d before its extension.
std::string frame_path(const std::string& path, int frame) {
  std::string pattern = path;
  if (pattern.find('%') == std::string::npos) {
    const size_t dot = pattern.rfind('.');
    pattern.insert(dot == std::string::npos ? pattern.size() : dot, "_%04d");
  }
  std::vector<char> buf(pattern.size() + 32);
  std::snprintf(buf.data(), buf.size(), pattern.c_str(), frame);
  return buf.data();
}

// The integrators (other than `integrator`) whose option tables have `name`.
std::vector<std::string> integrators_with_option(const std::string& name, const std::string& integrator) {
  std::vector<std::string> out;
  for (const char* other : {"pt", "rc", "pm"}) {
    if (integrator == other) continue;
    const int n = vrcGetIntegratorOptionCount(other);
    for (int i = 0; i < n; ++i) {
      VRCOptionInfo o;
      if (vrcGetIntegratorOption(other, i, &o) == VRC_ERROR_NONE && name == o.name) out.push_back(other);
    }
  }
  vrcGetError(nullptr, nullptr);
  return out;
}

const char* integrator_title(const std::string& integrator) {
  return integrator == "rc" ? "rc (radiance cache)" : integrator == "pm" ? "pm (photon mapping)" : "pt (path tracing)";
}

// Refuses an option the integrator does not have, naming the one that has it.
void check_option_belongs(const std::vector<VRCOptionInfo>& table, const std::string& integrator,
                          const std::string& flag, const std::string& name) {
  for (const VRCOptionInfo& o : table)
    if (name == o.name) return;
  const std::vector<std::string> owners = integrators_with_option(name, integrator);
  if (owners.empty()) return;  // unknown everywhere: the library's message names it
  std::string of;
  for (size_t i = 0; i < owners.size(); ++i) of += (i ? " and " : "") + std::string(integrator_title(owners[i]));
  fail(flag + " is an option of " + of + ", not of " + integrator + ": add --integrator " + owners.front());
}

// The number of integer conversions (%d, %04d) in a frame pattern, -1 if it holds any other.
int frame_conversions(const std::string& pattern) {
  int n = 0;
  for (size_t i = 0; i < pattern.size(); ++i) {
    if (pattern[i] != '%') continue;
    if (i + 1 < pattern.size() && pattern[i + 1] == '%') {
      ++i;
      continue;
    }
    size_t j = i + 1;
    while (j < pattern.size() && std::isdigit(static_cast<unsigned char>(pattern[j]))) ++j;
    if (j >= pattern.size() || (pattern[j] != 'd' && pattern[j] != 'i')) return -1;
    ++n;
    i = j;
  }
  return n;
}

// The scene file as JSON, for the checks the library does not make (null if it does not parse: the
// library has already said why).
nlohmann::json read_scene_json(const std::string& path) {
  std::ifstream in(path);
  if (!in) return nullptr;
  return nlohmann::json::parse(in, nullptr, /*allow_exceptions=*/false, /*ignore_comments=*/true);
}

// Before rendering frames first..last: every density file they name exists (a sequence with fewer
// files than frames failed at the first missing frame, after rendering the others).
void check_frame_files(const nlohmann::json& scene, const std::string& scene_path, int first, int last) {
  if (!scene.is_object() || !scene.contains("media") || !scene["media"].is_array()) return;
  namespace fs = std::filesystem;
  const fs::path base = fs::path(scene_path).parent_path();
  const nlohmann::json& media = scene["media"];
  for (size_t m = 0; m < media.size(); ++m) {
    const nlohmann::json& medium = media[m];
    if (!medium.is_object() || !medium.contains("density") || !medium["density"].is_object()) continue;
    const nlohmann::json& density = medium["density"];
    if (!density.contains("frames") || !density["frames"].is_string()) continue;
    const std::string pattern = density["frames"].get<std::string>();
    if (frame_conversions(pattern) != 1) continue;  // the library refuses it
    std::string label = "media[" + std::to_string(m) + "]";
    if (medium.contains("name") && medium["name"].is_string()) label += " '" + medium["name"].get<std::string>() + "'";
    std::vector<std::string> missing;
    int first_missing = -1;
    for (int f = first; f <= last; ++f) {
      std::vector<char> buf(pattern.size() + 32);
      std::snprintf(buf.data(), buf.size(), pattern.c_str(), f);
      fs::path file(buf.data());
      if (file.is_relative()) file = base / file;
      std::error_code ec;
      if (fs::is_regular_file(file, ec)) continue;
      if (first_missing < 0) first_missing = f;
      missing.push_back(buf.data());
    }
    if (!missing.empty())
      fail(label + ": " + std::to_string(missing.size()) + " of frames " + std::to_string(first) + " to " +
           std::to_string(last) + " have no density file, the first frame " + std::to_string(first_missing) + " ('" +
           missing.front() + "'); nothing was rendered");
  }
}

// Likely unit mistakes in the scene that still render: a field of view in radians, a spot cone
// narrower than a pixel (radians again, or a typo).
std::vector<std::string> scene_warnings(const nlohmann::json& scene, float fov_degrees, int width) {
  std::vector<std::string> out;
  constexpr double kDegrees = 180.0 / 3.14159265358979;
  char buf[256];
  if (fov_degrees <= 3.2f) {
    std::snprintf(buf, sizeof buf,
                  "the camera's fov is %g degrees (horizontal); if that is radians, write \"fov\": %.3g", double(fov_degrees),
                  double(fov_degrees) * kDegrees);
    out.push_back(buf);
  }
  const double pixel_degrees = double(fov_degrees) / std::max(width, 1);
  if (scene.is_object() && scene.contains("lights") && scene["lights"].is_array()) {
    const nlohmann::json& lights = scene["lights"];
    for (size_t i = 0; i < lights.size(); ++i) {
      const nlohmann::json& l = lights[i];
      if (!l.is_object() || !l.contains("type") || l["type"] != "spot" || !l.contains("cutoff_angle") ||
          !l["cutoff_angle"].is_number())
        continue;
      const double cutoff = l["cutoff_angle"].get<double>();
      if (cutoff >= pixel_degrees) continue;
      std::snprintf(buf, sizeof buf,
                    "lights[%zu]: the spot's cutoff_angle %g degrees is narrower than a pixel (%.3g degrees); if that is "
                    "radians, write \"cutoff_angle\": %.3g",
                    i, cutoff, pixel_degrees, cutoff * kDegrees);
      out.push_back(buf);
    }
  }
  return out;
}

void warn(const std::string& message) { std::fprintf(stderr, "%s: warning: %s\n", kProgram, message.c_str()); }

// Adds the library's warnings about the committed scene (vrcGetSceneWarnings) to `out`, each once.
void append_scene_warnings(const Handles& h, std::vector<std::string>& out) {
  const char* text = vrcGetSceneWarnings(h.scene);
  if (!text) fail_vrc(h.device, "reading the scene's warnings");
  const nlohmann::json list = nlohmann::json::parse(text, nullptr, /*allow_exceptions=*/false);
  if (!list.is_array()) return;
  for (const auto& w : list)
    if (w.is_string() && std::find(out.begin(), out.end(), w.get<std::string>()) == out.end())
      out.push_back(w.get<std::string>());
}

// --size WxH, or --width / --height (one of them keeps the scene's aspect ratio): the resolution to
// render at, given the scene's; {0, 0} keeps the scene's.
std::pair<int, int> resolution(const Args& args, int scene_w, int scene_h) {
  int w = args.width, h = args.height;
  if (!args.size.empty()) {
    if (w > 0 || h > 0) fail("--size and --width/--height exclude each other");
    const size_t x = args.size.find_first_of("xX");
    char* end = nullptr;
    const long sw = x == std::string::npos ? 0 : std::strtol(args.size.c_str(), &end, 10);
    const bool w_ok = x != std::string::npos && end == args.size.c_str() + x;
    const long sh = w_ok ? std::strtol(args.size.c_str() + x + 1, &end, 10) : 0;
    if (!w_ok || *end != '\0' || sw < 1 || sh < 1 || sw > 16384 || sh > 16384)
      fail("--size expects WxH with W and H in 1 to 16384, e.g. 640x360, got '" + args.size + "'");
    w = int(sw);
    h = int(sh);
  }
  if (w == 0 && h == 0) return {0, 0};
  if (w < 0 || w > 16384) fail("--width must lie in 1 to 16384, got " + std::to_string(w));
  if (h < 0 || h > 16384) fail("--height must lie in 1 to 16384, got " + std::to_string(h));
  if (w == 0) w = std::max(1, int(std::lround(double(h) * scene_w / scene_h)));
  if (h == 0) h = std::max(1, int(std::lround(double(w) * scene_h / scene_w)));
  return {std::min(w, 16384), std::min(h, 16384)};
}

// Sets the resolution of the scene's camera (its other parameters unchanged).
void resize_camera(Handles& h, const Args& args) {
  float origin[3], target[3], up[3], fov = 0.0f;
  int w = 0, ht = 0;
  check(vrcGetSceneCamera(h.scene, origin, target, up, &fov, &w, &ht), h.device, "reading the camera");
  const auto [nw, nh] = resolution(args, w, ht);
  if (nw == 0) return;
  check(vrcSceneSetCamera(h.scene, origin, target, up, fov, nw, nh), h.device, "setting the resolution");
}

int render(const Args& args, ProgressBar& progress) {
  if (args.scene.empty()) fail("a scene file is required (vrc-render SCENE.json -o OUT.exr)");
  const bool plan_only = args.output.empty() && (args.plan || !args.plan_json.empty());
  if (args.output.empty() && !plan_only) fail("an output file is required (-o OUT.exr)");
  if (!plan_only && !ends_with_nocase(args.output, ".exr")) fail("the output '" + args.output + "' must end in .exr");
  if (!args.plan_json.empty()) check_writable_folder(args.plan_json);
  std::vector<std::pair<std::string, std::string>> forces;
  for (const std::string& kv : args.forces) {
    const size_t eq = kv.find('=');
    const std::string effect = eq == std::string::npos ? kv : kv.substr(0, eq);
    const std::string value = eq == std::string::npos ? "" : kv.substr(eq + 1);
    if (eq == std::string::npos || effect.empty() || (value != "on" && value != "off"))
      fail("--force expects EFFECT=on or EFFECT=off, got '" + kv + "'");
    forces.emplace_back(effect, value);
  }
  if (args.spp_set && args.spp < 1) fail("--spp must be at least 1, got " + std::to_string(args.spp));
  if (!std::isfinite(args.exposure) || std::fabs(args.exposure) > 64)
    fail("--exposure must be a number of stops in [-64, 64], got " + std::to_string(args.exposure));
  if (args.target_error_set) check_nonnegative("--target-error", args.target_error, "a relMSE");
  if (args.time_limit_set) check_nonnegative("--time-limit", args.time_limit, "a number of seconds");
  if (args.preview_every_set) {
    check_nonnegative("--preview-every", args.preview_every, "a number of seconds");
    if (args.target_error <= 0 && args.time_limit <= 0)
      fail("--preview-every needs --target-error or --time-limit (a render of one pass has no image before its end)");
  }
  if (args.integrator == "auto" && !plan_only) {
    bool stop_rule = args.target_error > 0 || args.time_limit > 0;
    for (const std::string& kv : args.generic_options)  // --option target_error=E counts as well
      for (const char* name : {"target_error=", "time_limit="})
        if (kv.rfind(name, 0) == 0) stop_rule = stop_rule || std::strtod(kv.c_str() + std::strlen(name), nullptr) > 0;
    if (!stop_rule)
      fail("--integrator auto needs --target-error or --time-limit (it chooses by the time to reach one)");
    if (args.spp_set) fail("--spp is not an option of auto: the integrator it runs sizes its own passes");
  }
  (void)resolution(args, 1, 1);  // a bad --size fails before the scene loads
  const std::vector<VRCOptionInfo> table = option_table(args.integrator);
  for (const auto& [flag, name] : args.option_flags) check_option_belongs(table, args.integrator, flag, name);
  if (!plan_only) check_writable_folder(args.output);
  if (!args.stats.empty()) check_writable_folder(args.stats);
  // The debug views are checked before rendering, so a bad one fails before any image is written.
  for (const auto& [flag, path] : {std::pair<const char*, std::string>{"--debug-records", args.debug_records},
                                   std::pair<const char*, std::string>{"--debug-heatmap", args.debug_heatmap}}) {
    if (path.empty()) continue;
    if (args.integrator != "rc")
      fail(std::string(flag) + " needs --integrator rc (the debug views are the radiance cache's)");
    if (!ends_with_nocase(path, ".exr") && !ends_with_nocase(path, ".png"))
      fail(std::string(flag) + ": '" + path + "' must end in .exr or .png");
    check_writable_folder(path);
  }

  Handles h;
  h.device = vrcNewDevice(args.device.empty() ? nullptr : args.device.c_str());
  if (!h.device) fail_vrc(nullptr, "creating the device");
  const char* name = vrcGetDeviceString(h.device, "name");
  if (!name) fail_vrc(h.device, "querying the device name");
  const std::string device_name = name;

  h.scene = vrcNewScene(h.device);
  if (!h.scene) fail_vrc(h.device, "creating the scene");
  check(vrcSceneLoadFileFrame(h.scene, args.scene.c_str(), 0), h.device, "loading the scene");
  const nlohmann::json scene_json = read_scene_json(args.scene);
  int frame_count = 1;
  check(vrcGetSceneFrameCount(h.scene, &frame_count), h.device, "querying the frames");
  int first = 0, last = frame_count - 1;
  if (!args.frames.empty()) {
    const size_t colon = args.frames.find(':');
    char* end = nullptr;
    first = int(std::strtol(args.frames.c_str(), &end, 10));
    last = colon == std::string::npos ? first : int(std::strtol(args.frames.c_str() + colon + 1, &end, 10));
    if (*end != '\0' || first < 0 || last < first || last >= frame_count)
      fail("--frames '" + args.frames + "' must be F or F:L within the scene's " + std::to_string(frame_count) +
           " frame(s) (0 to " + std::to_string(frame_count - 1) + ")");
  }
  const bool sequence = last > first || frame_count > 1;
  if (!plan_only) check_frame_files(scene_json, args.scene, first, last);
  if (first != 0) check(vrcSceneLoadFileFrame(h.scene, args.scene.c_str(), first), h.device, "loading the scene");
  resize_camera(h, args);
  std::vector<std::string> warnings;
  {
    float fov = 0.0f;
    int w = 0;
    check(vrcGetSceneCamera(h.scene, nullptr, nullptr, nullptr, &fov, &w, nullptr), h.device, "reading the camera");
    warnings = scene_warnings(scene_json, fov, w);
  }
  check(vrcCommitScene(h.scene), h.device, "committing the scene");
  append_scene_warnings(h, warnings);

  h.renderer = vrcNewRenderer(h.device, args.integrator.c_str());
  if (!h.renderer) fail_vrc(h.device, "creating the renderer");
  check(vrcSetRendererScene(h.renderer, h.scene), h.device, "setting the scene");
  if (args.spp_set) check(vrcSetRenderer1i(h.renderer, "spp", args.spp), h.device, "setting spp");
  if (args.seed_set) check(vrcSetRenderer1i(h.renderer, "seed", args.seed), h.device, "setting seed");
  if (args.max_scatter_set)
    check(vrcSetRenderer1i(h.renderer, "max_scatter", args.max_scatter), h.device, "setting max_scatter");
  if (args.max_depth_set)
    check(vrcSetRenderer1i(h.renderer, "max_depth", args.max_depth), h.device, "setting max_depth");
  for (const auto& [name, value] : args.float_options)
    check(vrcSetRenderer1f(h.renderer, name.c_str(), float(value)), h.device, ("setting " + name).c_str());
  for (const auto& [name, value] : args.int_options)
    check(vrcSetRenderer1i(h.renderer, name.c_str(), value), h.device, ("setting " + name).c_str());
  for (const std::string& kv : args.generic_options) {
    size_t eq = kv.find('=');
    if (eq == std::string::npos || eq == 0) fail("--option expects NAME=VALUE, got '" + kv + "'");
    const std::string name = kv.substr(0, eq), text = kv.substr(eq + 1);
    check_option_belongs(table, args.integrator, "--option " + name, name);
    char* end = nullptr;
    double value = std::strtod(text.c_str(), &end);
    if (text.empty() || *end != '\0') fail("--option " + name + ": '" + text + "' is not a number");
    // The option's type from the integrator's table: an integer option takes vrcSetRenderer1i. A
    // name the table lacks goes to vrcSetRenderer1f, whose error names it.
    const auto it = std::find_if(table.begin(), table.end(), [&](const VRCOptionInfo& o) { return name == o.name; });
    if (it != table.end() && it->type == VRC_OPTION_INT) {
      if (value != double(int(value))) fail("--option " + name + " takes an integer, got '" + text + "'");
      check(vrcSetRenderer1i(h.renderer, name.c_str(), int(value)), h.device, ("setting " + name).c_str());
    } else {
      check(vrcSetRenderer1f(h.renderer, name.c_str(), float(value)), h.device, ("setting " + name).c_str());
    }
  }
  if (!args.metric.empty()) {
    if (args.metric != "first" && args.metric != "second")
      fail("--metric must be 'first' or 'second', got '" + args.metric + "'");
    check(vrcSetRenderer1i(h.renderer, "metric", args.metric == "first" ? 1 : 2), h.device, "setting metric");
  }
  if (args.target_error_set)
    check(vrcSetRenderer1f(h.renderer, "target_error", float(args.target_error)), h.device, "setting --target-error");
  if (args.time_limit_set)
    check(vrcSetRenderer1f(h.renderer, "time_limit", float(args.time_limit)), h.device, "setting --time-limit");
  PassWatcher watcher;
  watcher.progress = &progress;
  watcher.preview_every = args.preview_every;
  check(vrcSetRendererPassFunction(h.renderer, &PassWatcher::callback, &watcher), h.device, "setting the pass function");
  for (const auto& [effect, value] : forces)
    check(vrcSetRendererForce(h.renderer, effect.c_str(), value.c_str()), h.device, ("forcing " + effect).c_str());
  check(vrcSetRendererProgressFunction(h.renderer, &ProgressBar::callback, &progress), h.device,
        "setting the progress function");

  if (args.plan || !args.plan_json.empty()) {
    const char* plan_text = vrcGetRendererPlan(h.renderer);
    if (!plan_text) fail_vrc(h.device, "planning");
    nlohmann::json plan = nlohmann::json::parse(plan_text, nullptr, /*allow_exceptions=*/false);
    if (!plan.is_object() || !plan["effects"].is_array()) fail("the renderer returned a plan that is not a JSON object");
    if (args.plan) {
      std::printf("%-14s %-7s %-44s %-9s %s\n", "effect", "plan", "method", "estimate", "reason");
      for (const auto& e : plan["effects"]) {
        char est[32] = "-";
        if (e["estimate"].is_number()) std::snprintf(est, sizeof est, "%.3g", e["estimate"].get<double>());
        std::printf("%-14s %-7s %-44s %-9s %s\n", e["name"].get<std::string>().c_str(),
                    e["enabled"].get<bool>() ? "kept" : "skipped", e["method"].get<std::string>().c_str(), est,
                    e["reason"].get<std::string>().c_str());
      }
    }
    if (!args.plan_json.empty()) {
      errno = 0;
      std::ofstream out(args.plan_json, std::ios::trunc);
      if (!out) fail("cannot write '" + args.plan_json + "': " + (errno ? std::strerror(errno) : "cannot open file"));
      out << plan.dump(2) << '\n';
      out.close();
      if (!out) fail("cannot write '" + args.plan_json + "': write failed");
    }
    if (plan_only) return 0;
  }
  for (const std::string& w : warnings) warn(w);

  for (int frame = first; frame <= last; ++frame) {
  if (frame != first) {
    check(vrcSceneLoadFileFrame(h.scene, args.scene.c_str(), frame), h.device, "loading the frame");
    resize_camera(h, args);
    check(vrcCommitScene(h.scene), h.device, "committing the frame");
    const size_t printed = warnings.size();
    append_scene_warnings(h, warnings);
    for (size_t i = printed; i < warnings.size(); ++i) warn(warnings[i]);
    check(vrcSetRendererScene(h.renderer, h.scene), h.device, "setting the frame");
  }
  // An animation writes one image per frame: OUT_0007.exr (or OUT's own %d pattern).
  const std::string output = sequence ? frame_path(args.output, frame) : args.output;
  const std::string png = output.substr(0, output.size() - 4) + ".png";
  const std::string stats_path = sequence && !args.stats.empty() ? frame_path(args.stats, frame) : args.stats;
  watcher.preview_path = output;
  watcher.last_preview = std::chrono::steady_clock::now();
  const auto start = std::chrono::steady_clock::now();
  check(vrcRender(h.renderer), h.device, "rendering");
  const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  progress.finish();

  int width = 0, height = 0, spp = 0;
  check(vrcGetFramebufferSize(h.renderer, &width, &height), h.device, "querying the image size");
  // "auto" has no spp of its own: the integrator it ran says in the stats (read below).
  if (args.integrator != "auto") check(vrcGetRenderer1i(h.renderer, "spp", &spp), h.device, "querying spp");
  std::vector<float> rgb(size_t(3) * size_t(width) * size_t(height));
  check(vrcGetFramebuffer(h.renderer, rgb.data(), rgb.size()), h.device, "reading the image");
  check(vrcWriteImage(output.c_str(), rgb.data(), width, height), h.device, "writing the image");
  if (args.exposure != 0.0) {
    // The PNG only: the EXR keeps the renderer's linear values.
    std::vector<float> exposed(rgb);
    const float scale = float(std::exp2(args.exposure));
    for (float& v : exposed) v *= scale;
    check(vrcWriteImage(png.c_str(), exposed.data(), width, height), h.device, "writing the PNG");
  } else {
    check(vrcWriteImage(png.c_str(), rgb.data(), width, height), h.device, "writing the PNG");
  }
  for (const auto& [view, path] : {std::pair<const char*, std::string>{"records", args.debug_records},
                                   std::pair<const char*, std::string>{"heatmap", args.debug_heatmap}}) {
    if (path.empty()) continue;
    std::vector<float> img(rgb.size());
    check(vrcGetRendererImage(h.renderer, view, img.data(), img.size()), h.device, (std::string("reading the ") + view + " view").c_str());
    check(vrcWriteImage(path.c_str(), img.data(), width, height), h.device, ("writing " + path).c_str());
  }

  if (std::all_of(rgb.begin(), rgb.end(), [](float v) { return v == 0.0f; }))
    warn("every pixel of '" + output + "' is 0: no light reaches the camera (--plan shows which lights are shut in " +
         "and dropped)");

  const char* stats_text = vrcGetRendererStats(h.renderer);
  if (!stats_text) fail_vrc(h.device, "reading the render statistics");
  nlohmann::json stats = nlohmann::json::parse(stats_text, nullptr, /*allow_exceptions=*/false);
  if (!stats.is_object()) fail("the renderer returned statistics that are not a JSON object");
  // What the summary and the stats file need, filled from the CLI's own view where the renderer
  // left something out (its own values win).
  stats.emplace("integrator", args.integrator);
  stats.emplace("width", width);
  stats.emplace("height", height);
  stats.emplace("spp", spp);
  if (stats["spp"].is_number()) spp = stats["spp"].get<int>();
  stats.emplace("time_s", wall_s);
  stats.emplace("device", device_name);
  stats["output"] = output;
  if (sequence) stats["frame"] = frame;
  const double time_s = stats["time_s"].is_number() ? stats["time_s"].get<double>() : wall_s;
  const double samples = double(width) * double(height) * double(spp);
  const double rate = stats.contains("samples_per_second") && stats["samples_per_second"].is_number()
                          ? stats["samples_per_second"].get<double>()
                          : (time_s > 0 ? samples / time_s : 0.0);

  if (!stats_path.empty()) {
    errno = 0;
    std::ofstream out(stats_path, std::ios::trunc);
    if (!out) fail("cannot write '" + stats_path + "': " + (errno ? std::strerror(errno) : "cannot open file"));
    out << stats.dump(2) << '\n';
    out.close();
    if (!out) fail("cannot write '" + stats_path + "': write failed");
  }

  if (!args.quiet) {
    char time_buf[32];
    std::snprintf(time_buf, sizeof time_buf, "%.3f", time_s);
    std::string work = si(rate) + " samples/s";
    if (args.integrator == "rc" || args.integrator == "pm") {
      // What was traced: the camera rays (spp a pixel), the surface term's paths (surface_spp a
      // pixel, 0: 16 x spp) and rc's records or pm's photon paths.
      // A progressive render's passes each trace that many (spp_total: their camera rays a pixel).
      const double pixels = double(width) * double(height);
      const int surface_spp = stats.value("surface_spp", 0), passes = stats.value("passes", 1);
      const double rays = stats.value("spp_total", double(spp));
      const double camera_rays = pixels * rays,
                   paths = pixels * (surface_spp > 0 ? double(surface_spp) * passes : 16 * rays);
      work = si(camera_rays) + " camera rays + " + si(paths) + " surface-term paths, " +
             si(time_s > 0 ? (camera_rays + paths) / time_s : 0.0) + "/s";
      if (args.integrator == "pm") {
        work += "; " + si(double(stats.value("photons", 0))) + " photon paths";
      } else if (stats.contains("cache") && stats["cache"].is_object() && stats["cache"].contains("records") &&
                 stats["cache"]["records"].is_object()) {
        double records = 0.0;
        for (const auto& [name, n] : stats["cache"]["records"].items())
          if (n.is_number()) records += n.get<double>();
        work += "; " + si(records) + " cache records";
      }
    }
    const int passes = stats.value("passes", 1);
    if (passes > 1 || stats.value("stop_reason", std::string("single")) != "single") {
      // A progressive render: its passes, their samples, the estimate and why it stopped.
      char buf[160];
      const double total = stats.value("spp_total", double(spp));
      if (stats["error_estimate"].is_number())
        std::snprintf(buf, sizeof buf, "%d passes, %.0f spp, relMSE estimate %.3g, stopped by %s", passes, total,
                      stats["error_estimate"].get<double>(), stats.value("stop_reason", std::string("?")).c_str());
      else
        std::snprintf(buf, sizeof buf, "%d pass, %.0f spp, no error estimate (one pass), stopped by %s", passes, total,
                      stats.value("stop_reason", std::string("?")).c_str());
      std::printf("rendered %dx%d, %s in %s s (%s) on %s -> %s\n", width, height, buf, time_buf, work.c_str(),
                  device_name.c_str(), output.c_str());
    } else {
      std::printf("rendered %dx%d, %d spp in %s s (%s) on %s -> %s\n", width, height, spp, time_buf, work.c_str(),
                  device_name.c_str(), output.c_str());
    }
  }
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  Args args;
  CLI::App app{"Renders a vrc JSON scene (docs/scene-format.md) to an EXR (linear) and a PNG beside it (8-bit sRGB, "
               "clamped to [0,1] after --exposure).",
               kProgram};
  app.add_option("scene", args.scene, "scene file (JSON, or Mitsuba 3 XML: a name ending in .xml)");
  app.add_option("-o,--output", args.output, "output image (.exr); a PNG with the same name is written too");
  app.add_option("--frames", args.frames,
                 "an animated scene's frames to render, F or F:L (default: all); each to OUT_%04d.exr or OUT's own %d");
  app.add_option("--integrator", args.integrator, "integrator: pt, rc, pm or auto (needs --target-error or --time-limit)")->capture_default_str();
  auto* spp = app.add_option("--spp", args.spp, "samples per pixel (>= 1)");
  auto* seed = app.add_option("--seed", args.seed, "random seed");
  app.add_option("--device", args.device, "OpenCL device: default, cpu, gpu or P:D (see --list-devices)");
  auto* max_scatter = app.add_option("--max-scatter", args.max_scatter, "pt: most scattering events in media per path (-1: unlimited)");
  auto* max_depth = app.add_option("--max-depth", args.max_depth,
                                   "pt: most interactions per path (surface bounces + medium scatterings); pm: per photon path");
  app.add_option("--width", args.width, "image width in pixels (default: the scene's; alone, keeps its aspect ratio)");
  app.add_option("--height", args.height, "image height in pixels (default: the scene's; alone, keeps its aspect ratio)");
  app.add_option("--size", args.size, "image size WxH in pixels, e.g. 640x360 (default: the scene's camera)");
  app.add_option("--exposure", args.exposure,
                 "the PNG's exposure in stops: values times 2^E before clamping to [0,1] (the EXR stays linear)")
      ->capture_default_str();
  app.add_option("--stats", args.stats, "write render statistics as JSON to this file");
  // rc (radiance cache) options; see docs/c-api.md for defaults and units.
  struct FloatFlag { const char* flag; const char* name; const char* help; };
  const FloatFlag float_flags[] = {
      {"--tolerance", "tolerance", "rc: relative error tolerance of the valid radius"},
      {"--min-radius-px", "min_radius_px", "rc: smallest record radius in pixels"},
      {"--max-radius-px", "max_radius_px", "rc: largest record radius in pixels"},
      {"--min-radius", "min_radius", "rc: smallest record radius in world units"},
      {"--max-radius", "max_radius", "rc: largest record radius in world units"},
  };
  std::vector<std::pair<CLI::Option*, std::string>> float_opts;
  std::vector<double> float_values(sizeof float_flags / sizeof float_flags[0]);
  for (size_t i = 0; i < float_values.size(); ++i)
    float_opts.emplace_back(app.add_option(float_flags[i].flag, float_values[i], float_flags[i].help), float_flags[i].name);
  int samples = 0;
  auto* samples_opt = app.add_option("--record-samples", samples, "rc: light samples per cache record");
  int sh_order = 0;
  auto* sh_order_opt = app.add_option(
      "--sh-order", sh_order,
      "rc: spherical-harmonic order of records in anisotropic media, 1-8 (0: chosen from g and the tolerance)");
  auto* metric_opt = app.add_option("--metric", args.metric, "rc: valid-radius metric, first or second");
  int photons = 0;
  auto* photons_opt = app.add_option("--photons", photons, "pm: photon paths emitted");
  app.add_option("--option", args.generic_options,
                 "any renderer option by name, NAME=VALUE (repeatable; e.g. --option ms=0; the list below, --options)");
  app.add_option("--debug-records", args.debug_records, "rc: write the record positions/radii view here (.exr/.png)");
  app.add_option("--debug-heatmap", args.debug_heatmap, "rc: write the records-per-pixel heat map here (.exr/.png)");
  auto* target_error = app.add_option("--target-error", args.target_error,
                                      "render passes until the estimated relMSE is at most E (docs/accuracy.md)");
  auto* time_limit = app.add_option("--time-limit", args.time_limit, "render passes for at most S seconds");
  auto* preview_every = app.add_option("--preview-every", args.preview_every,
                                       "with --target-error or --time-limit: write the image so far to -o every S seconds");
  app.add_flag("--plan", args.plan, "print the effects plan (docs/plan.md); without -o, render nothing");
  app.add_option("--plan-json", args.plan_json, "write the effects plan as JSON to this file");
  app.add_option("--force", args.forces,
                 "override the planner, EFFECT=on|off (repeatable; ss_lights, ss_surfaces, ms, surface_cache, light:N)");
  app.add_flag("--list-devices", args.list_devices, "list the OpenCL devices and exit");
  app.add_flag("--options", args.list_options,
               "list the renderer options of --integrator (type, default, range, meaning) and exit");
  app.footer(options_footer());
  app.add_flag("-q,--quiet", args.quiet, "no progress bar and no summary line");
  app.add_flag("-v,--verbose", args.verbose, "print device build logs after an error");
  app.set_version_flag("--version", std::string(vrcGetVersion()));

  ProgressBar progress;  // outlives the try block: the error path erases it
  try {
    try {
      app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
      if (e.get_exit_code() == static_cast<int>(CLI::ExitCodes::Success)) return app.exit(e);  // --help, --version
      const std::string what = e.what();
      fail(what.substr(0, what.find('\n')));
    }
    args.spp_set = spp->count() > 0;
    args.seed_set = seed->count() > 0;
    args.max_scatter_set = max_scatter->count() > 0;
    args.max_depth_set = max_depth->count() > 0;
    args.target_error_set = target_error->count() > 0;
    args.time_limit_set = time_limit->count() > 0;
    args.preview_every_set = preview_every->count() > 0;
    for (size_t i = 0; i < float_opts.size(); ++i)
      if (float_opts[i].first->count() > 0) args.float_options[float_opts[i].second] = float_values[i];
    if (samples_opt->count() > 0) args.int_options["record_samples"] = samples;
    if (sh_order_opt->count() > 0) args.int_options["sh_order"] = sh_order;
    if (photons_opt->count() > 0) args.int_options["photons"] = photons;
    // Which option each integrator-specific flag sets, to name the integrator it needs.
    const std::pair<CLI::Option*, const char*> flag_options[] = {
        {max_scatter, "max_scatter"}, {max_depth, "max_depth"}, {samples_opt, "record_samples"},
        {sh_order_opt, "sh_order"}, {photons_opt, "photons"}, {metric_opt, "metric"}};
    for (const auto& [opt, name] : flag_options)
      if (opt->count() > 0) args.option_flags.emplace_back(opt->get_name(), name);
    for (size_t i = 0; i < float_opts.size(); ++i)
      if (float_opts[i].first->count() > 0) args.option_flags.emplace_back(float_opts[i].first->get_name(), float_opts[i].second);
    if (args.list_devices) return list_devices();
    if (args.list_options) return list_options(args.integrator);

    std::signal(SIGINT, on_sigint);
    progress.enable(!args.quiet && isatty(STDERR_FILENO));
    return render(args, progress);
  } catch (const Failure& f) {
    progress.erase();
    std::fprintf(stderr, "%s: %s\n", kProgram, f.message.c_str());
    if (args.verbose && !f.detail.empty()) std::fprintf(stderr, "%s\n", f.detail.c_str());
    return 1;
  } catch (const std::exception& e) {
    progress.erase();
    const std::string what = e.what();
    std::fprintf(stderr, "%s: %s\n", kProgram, what.substr(0, what.find('\n')).c_str());
    return 1;
  }
}
