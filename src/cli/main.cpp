// The `tressel` command: render stills, print the default scene, report counts.
#include <sys/stat.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <memory>
#include <thread>

#include "accel/accel.h"
#include "core/atomic_file.h"
#include "core/cancel.h"
#include "core/error.h"
#include "core/file_watch.h"
#include "hair/export.h"
#include "hair/texel.h"
#include "image/image_io.h"
#include "scene/model.h"
#include "scene/scene.h"
#include "still/still.h"
#include "tressel/version.h"

using namespace tressel;
namespace fs = std::filesystem;

namespace {

struct RenderOptions {
  std::string scene_path, output;
  int spp = 0, width = 0, height = 0, threads = -1;
  std::string mode;  ///< used when mode_given: else the scene's render.mode
  bool mode_given = false;
  bool quiet = false, no_preview = false;
  std::string pixel_bounds;  ///< "x0,x1,y0,y1", or empty: the whole frame
  std::string layers;        ///< "all", a list, or empty: the scene's output.layers
  int frame = -1;            ///< -1: not given
  bool watch = false;        ///< --watch: re-render at preview settings on every change
  int watch_count = 0;       ///< --watch-count: stop after this many pictures (0: never)
  bool dry_run = false;      ///< --dry-run: print the output path and frame size, render nothing
};

/// "x0,x1,y0,y1" (pbrt-v4's --pixelbounds: half-open ranges) as bounds; each a
/// non-negative integer, and each range non-empty.
scene::PixelBounds parse_pixel_bounds(const std::string& text) {
  const std::string what = "--pixel-bounds \"" + text + "\": ";
  int v[4];
  size_t pos = 0;
  for (int k = 0; k < 4; ++k) {
    const size_t end = k < 3 ? text.find(',', pos) : text.size();
    const std::string field = end == std::string::npos ? "" : text.substr(pos, end - pos);
    const bool digits =
        !field.empty() && field.size() <= 5 && std::all_of(field.begin(), field.end(), [](char c) {
          return std::isdigit(static_cast<unsigned char>(c));
        });
    if (!digits)
      throw InputError(what +
                       "must be x0,x1,y0,y1: four integers 0..16384, pixels [x0, x1) x [y0, y1)");
    v[k] = std::stoi(field);
    pos = end + 1;
  }
  if (v[0] >= v[1] || v[2] >= v[3])
    throw InputError(what + "must be x0 < x1 and y0 < y1 (the ranges are half-open)");
  return {v[0], v[1], v[2], v[3]};
}

/// The output path of frame `frame` (-1: no --frame), where `frames` says the scene has
/// a camera orbit or --frame was given; otherwise the path is used as it is. In the
/// file name, the first run of '#' becomes the zero-padded frame number
/// ("out.####.exr" -> "out.0007.exr"), or the first %d or %0Nd (N 1..9) the printf-style
/// number; "%%" is a literal %, and any other % is itself. Without a pattern, a frame
/// given goes before the extension as .NNNN.
std::string frame_path(const std::string& path, int frame, bool frames) {
  if (!frames) return path;
  const auto slash = path.find_last_of('/');
  const size_t base = slash == std::string::npos ? 0 : slash + 1;
  const int f = std::max(frame, 0);
  std::string out = path.substr(0, base);
  bool done = false;
  for (size_t i = base; i < path.size();) {
    const char c = path[i];
    if (!done && c == '#') {
      size_t n = 0;
      while (i + n < path.size() && path[i + n] == '#') ++n;
      std::string num = std::to_string(f);
      if (num.size() < n) num.insert(0, n - num.size(), '0');
      out += num, i += n, done = true;
      continue;
    }
    if (c == '%' && i + 1 < path.size() && path[i + 1] == '%') {
      out += '%', i += 2;
      continue;
    }
    if (!done && c == '%') {
      size_t k = i + 1;
      const bool zero = k < path.size() && path[k] == '0';
      if (zero) ++k;
      int width = 0;
      if (zero && k < path.size() && path[k] >= '1' && path[k] <= '9') width = path[k++] - '0';
      if (k < path.size() && path[k] == 'd' && (!zero || width > 0)) {
        std::string num = std::to_string(f);
        if (num.size() < size_t(width)) num.insert(0, size_t(width) - num.size(), '0');
        out += num, i = k + 1, done = true;
        continue;
      }
    }
    out += c, ++i;
  }
  if (done || frame < 0) return out;
  char num[32];
  std::snprintf(num, sizeof num, ".%04d", frame);
  const auto dot = out.find_last_of('.');
  return dot != std::string::npos && dot >= base ? out.substr(0, dot) + num + out.substr(dot)
                                                 : out + num;
}

scene::Scene load(const std::string& path) {
  return path.empty() ? scene::default_scene() : scene::load_scene(path);
}

bool ends_with(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() &&
         s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

/// Checks that `path` can be written, before any work: its directory exists,
/// it is not a directory itself, it has a file name, and (when given) it ends
/// in `ext`.
void check_writable(const std::string& path, const std::string& ext = "") {
  if (!ext.empty() && !ends_with(path, ext))
    throw InputError("output " + path + ": must end in " + ext);
  const auto slash = path.find_last_of('/');
  const std::string base = slash == std::string::npos ? path : path.substr(slash + 1);
  if (base.empty() || base == ext || base == "." || base == "..")
    throw InputError("output " + path + ": needs a file name" +
                     (ext.empty() ? std::string() : " before " + ext));
  struct stat st;
  if (slash != std::string::npos && slash > 0) {
    std::string dir = path.substr(0, slash);
    if (stat(dir.c_str(), &st) != 0 || !S_ISDIR(st.st_mode))
      throw InputError("output " + path + ": directory " + dir + " does not exist");
  }
  if (stat(path.c_str(), &st) == 0 && S_ISDIR(st.st_mode))
    throw InputError("output " + path + ": is a directory");
}

/// "ellipse 0.001, names 0.000, ..." for the style's phases.
std::string style_phases(const scene::Model& m) {
  std::string line;
  char buf[96];
  for (const style::PhaseTime& p : m.styled.phases) {
    std::snprintf(buf, sizeof buf, "%s%s %.3f", line.empty() ? "" : ", ", p.name.c_str(),
                  p.seconds);
    line += buf;
  }
  return line;
}

void check_output_path(const std::string& path) {
  check_writable(path, ".exr");
}

/// The file a path names once links, "." and ".." are resolved (for a file
/// that does not exist yet, its resolved directory and its name).
std::string resolved(const std::string& path) {
  std::error_code ec;
  fs::path p = fs::weakly_canonical(fs::absolute(path, ec), ec);
  return ec ? path : p.string();
}

/// The files one command reads and writes. Before any work, every output is
/// checked: writable, not one of the inputs (through links and "./" too: the
/// run would overwrite what it reads), and not another output.
struct Files {
  std::vector<std::pair<std::string, std::string>> inputs;  ///< path, what it is
  std::vector<std::string> outputs;

  void input(const std::string& path, const std::string& what) {
    if (!path.empty()) inputs.push_back({path, what});
  }
  /// The scene file and the files the scene reads.
  void scene_inputs(const std::string& scene_path, const scene::Scene& sc) {
    input(scene_path, "the scene file");
    if (sc.head.source == scene::HeadSource::obj)
      input(scene::resolve_path(sc, sc.head.path), "the head OBJ (/head/path)");
    input(sc.scalp.obj, "the scalp OBJ (/scalp/obj)");
    input(sc.hair_file.path, "the hair file (/hair/path)");
  }
  void check() const {
    for (size_t i = 0; i < outputs.size(); ++i) {
      const std::string out = resolved(outputs[i]);
      for (const auto& [in, what] : inputs)
        if (resolved(in) == out)
          throw InputError("output " + outputs[i] + ": is " + what + " (" + in +
                           "); refusing to overwrite an input");
      for (size_t k = 0; k < i; ++k)
        if (resolved(outputs[k]) == out)
          throw InputError("output " + outputs[i] + ": is also output " + outputs[k]);
    }
  }
};

void print_warnings(const scene::Model& m) {
  if (m.head_fit)
    for (const std::string& w : m.head_fit->warnings)
      std::fprintf(stderr, "tressel: warning: %s\n", w.c_str());
  for (const std::string& w : m.scalp.warnings)
    std::fprintf(stderr, "tressel: warning: %s\n", w.c_str());
}

/// What /head/fit found, and the head object that freezes it.
void print_head_fit(const scene::Scene& sc, const scene::Model& m) {
  if (!m.head_fit) return;
  const head::HeadFit& f = *m.head_fit;
  auto how = [](bool inferred) { return inferred ? "inferred" : "given"; };
  const std::string units = f.units_inferred ? "inferred: " + f.units_name : "given";
  std::printf("head fit        up %s (%s), forward %s (%s), %g mesh units per scene unit (%s)\n",
              head::axis_names()[size_t(f.up)].c_str(), how(f.up_inferred),
              head::axis_names()[size_t(f.forward)].c_str(), how(f.forward_inferred),
              f.units_per_scene_unit, units.c_str());
  const Vec3 c = f.cranium.sphere.center;
  std::printf(
      "  cranium       sphere radius %.4f at [%.4f, %.4f, %.4f]: %zu vertices above y = %.4f, "
      "RMS residual %.1f%% of the radius\n",
      f.cranium.sphere.radius, c.x, c.y, c.z, f.cranium.vertices, f.cranium.cut,
      100 * f.cranium.residual);
  std::printf("  to freeze it, replace /head with:\n    %s\n",
              scene::frozen_head_json(sc, f.transform).c_str());
}

/// The command line's settings over the scene's.
void apply_render_options(scene::Scene& sc, const RenderOptions& o) {
  if (o.spp) sc.render.spp = o.spp;
  if (o.width) sc.render.width = o.width;
  if (o.height) sc.render.height = o.height;
  if (o.threads >= 0) sc.render.threads = o.threads;
  if (o.mode_given) {
    const auto& names = scene::render_mode_names();
    auto it = std::find(names.begin(), names.end(), o.mode);
    if (it == names.end())
      throw InputError("--mode \"" + o.mode + "\": must be strands, texels, raster or auto");
    sc.render.mode = scene::RenderMode(it - names.begin());
  }
  if (!o.pixel_bounds.empty()) {
    sc.render.pixel_bounds = parse_pixel_bounds(o.pixel_bounds);
    const std::string why =
        scene::pixel_bounds_problem(sc.render.pixel_bounds, sc.render.width, sc.render.height);
    if (!why.empty()) throw InputError("--pixel-bounds " + o.pixel_bounds + ": " + why);
  }
  if (o.frame >= 0) {
    const int frames = sc.camera.orbit.frames;
    if (frames == 0)
      throw InputError("--frame " + std::to_string(o.frame) + ": " + sc.source +
                       " has no camera.orbit (its frames are the orbit's)");
    if (o.frame >= frames)
      throw InputError("--frame " + std::to_string(o.frame) + ": the orbit has " +
                       std::to_string(frames) + " frames (0.." + std::to_string(frames - 1) + ")");
    sc.render.frame = o.frame;
  }
  if (!o.layers.empty()) sc.output.layers = scene::parse_layers(o.layers, "--layers " + o.layers);
  if (!o.output.empty()) sc.output.path = o.output;
  sc.output.path = frame_path(sc.output.path, o.frame, sc.camera.orbit.frames > 0 || o.frame >= 0);
  if (o.no_preview) sc.output.preview = false;
}

/// The render's outputs (the EXR and its preview), checked before any work.
void check_render_outputs(const std::string& scene_path, const scene::Scene& sc) {
  check_output_path(sc.output.path);
  image::check_available();  // before any work: a render's end needs it
  Files files;
  files.scene_inputs(scene_path, sc);
  files.outputs.push_back(sc.output.path);
  if (sc.output.preview) {
    check_writable(image::preview_path(sc.output.path));
    files.outputs.push_back(image::preview_path(sc.output.path));
  }
  files.check();
}

/// Writes the EXR and (if the scene asks for it) its PNG preview, renamed
/// together: all or nothing. Returns what it wrote, for the message.
std::string write_render_outputs(const scene::Scene& sc, const Image& image) {
  AtomicOutputs outputs;
  image::write_exr(sc.output.path, image, &outputs);
  std::string png;
  if (sc.output.preview) {
    png = image::preview_path(sc.output.path);
    image::write_png_preview(png, image, sc.render.exposure, &outputs);
  }
  outputs.commit();
  return png.empty() ? sc.output.path : sc.output.path + " and " + png;
}

int cmd_render(const RenderOptions& o) {
  scene::Scene sc = load(o.scene_path);
  apply_render_options(sc, o);
  check_render_outputs(o.scene_path, sc);
  if (o.dry_run) {
    // What the render would write, and the frame, without modeling (for scripts).
    std::printf("output %s\nframe %d %d\n", sc.output.path.c_str(), sc.render.width,
                sc.render.height);
    return 0;
  }

  if (sc.render.mode == scene::RenderMode::raster && sc.render.shadows && !o.quiet)
    std::fprintf(stderr,
                 "tressel: note: the raster reference draws no shadows (render.shadows is "
                 "ignored; compare it with the ray tracer with shadows off)\n");
  accel::Device device(sc.render.threads);
  if (!o.quiet) std::fprintf(stderr, "modeling %s ...\n", sc.source.c_str());
  scene::Model model = scene::build_model(sc, device);
  print_warnings(model);
  still::Result r = still::render(sc, model, device, !o.quiet);
  for (const std::string& w : r.warnings) std::fprintf(stderr, "tressel: warning: %s\n", w.c_str());
  const std::string wrote = write_render_outputs(sc, r.image);
  if (!o.quiet) {
    std::printf("wrote %s\n", wrote.c_str());
    std::printf("  %-15s %d x %d, %d spp, mode %s\n", "image", sc.render.width, sc.render.height,
                sc.render.spp, scene::render_mode_names()[size_t(r.mode)].c_str());
    const scene::PixelBounds& b = sc.render.pixel_bounds;
    if (!b.whole())
      std::printf("  %-15s pixels [%d, %d) x [%d, %d) of the frame\n", "tile", b.x0, b.x1, b.y0,
                  b.y1);
    if (sc.camera.orbit.frames > 0)
      std::printf("  %-15s %d of %d (camera orbit)\n", "frame", sc.render.frame,
                  sc.camera.orbit.frames);
    std::printf("  %-15s %zu (curly volumes)\n", "hair quads", model.styled.volumes.size());
    std::printf("  %-15s %zu\n", "hairs", model.strands.size());
    std::printf("  %-15s %.3f s (head %.3f, scalp %.3f, style %.3f, hair %.3f)\n", "modeling",
                model.total_seconds(), model.head_seconds, model.scalp_seconds, model.style_seconds,
                model.hair_seconds);
    if (!model.styled.phases.empty())
      std::printf("  %-15s %s\n", "  style phases", style_phases(model).c_str());
    for (const auto& [label, value] : r.stats)
      std::printf("  %-15s %s\n", label.c_str(), value.c_str());
  }
  return 0;
}

// ---------------------------------------------------------------------------
// tressel render --watch: a live styling loop. The main thread watches the
// scene file and every file it names; each change starts a render on a worker
// thread (a WatchRender), and a newer change abandons the one in flight through
// its CancelFlag. Only the main thread prints; it reads a render's results
// after joining its thread.

/// --watch's preview settings: at most kPreviewSpp samples per pixel unless
/// --spp is given, and at most kPreviewSize pixels on the long side (the aspect
/// kept) unless --width or --height is given or only a region of the frame is
/// rendered (its pixel bounds are the frame's).
constexpr int kPreviewSpp = 4, kPreviewSize = 512;
/// One save is one change: the files must stay unchanged this long (at most
/// kSettleMaxMs) before a render starts.
constexpr int kSettleMs = 75, kSettleMaxMs = 2000;

void apply_preview_settings(scene::RenderSettings& r, const RenderOptions& o) {
  if (!o.spp) r.spp = std::min(r.spp, kPreviewSpp);
  const int long_side = std::max(r.width, r.height);
  if (!o.width && !o.height && r.pixel_bounds.whole() && long_side > kPreviewSize) {
    const double s = double(kPreviewSize) / double(long_side);
    r.width = std::max(1, int(std::lround(r.width * s)));
    r.height = std::max(1, int(std::lround(r.height * s)));
  }
}

/// One render of the watch loop on its own thread: model, render, write. A
/// cancelled or failed render writes nothing. The results are the thread's
/// until join().
class WatchRender {
 public:
  enum class Outcome { rendered, cancelled, failed };

  explicit WatchRender(scene::Scene sc) : scene_(std::move(sc)), thread_([this] { run(); }) {}
  ~WatchRender() {
    cancel();
    join();
  }
  WatchRender(const WatchRender&) = delete;
  WatchRender& operator=(const WatchRender&) = delete;

  /// Abandons the render at its next check (between modeling stages, tiles, passes).
  void cancel() { cancel_.store(true); }
  bool done() const { return done_.load(std::memory_order_acquire); }
  void join() {
    if (thread_.joinable()) thread_.join();
  }

  // After join():
  Outcome outcome() const { return outcome_; }
  const scene::Scene& scene() const { return scene_; }
  const std::string& message() const { return message_; }  ///< what was written, or the error
  const std::vector<std::string>& warnings() const { return warnings_; }
  double seconds() const { return seconds_; }
  scene::RenderMode mode() const { return mode_; }

 private:
  void run() {
    const auto t0 = std::chrono::steady_clock::now();
    try {
      accel::Device device(scene_.render.threads);
      scene::Model model = scene::build_model(scene_, device, scene::Stage::hair, &cancel_);
      warnings_.clear();
      if (model.head_fit) warnings_ = model.head_fit->warnings;
      warnings_.insert(warnings_.end(), model.scalp.warnings.begin(), model.scalp.warnings.end());
      still::Result r = still::render(scene_, model, device, false, &cancel_);
      warnings_.insert(warnings_.end(), r.warnings.begin(), r.warnings.end());
      check_cancel(&cancel_);  // finished, but a newer change is waiting: write nothing
      mode_ = r.mode;
      message_ = write_render_outputs(scene_, r.image);
      outcome_ = Outcome::rendered;
    } catch (const Cancelled&) {
      outcome_ = Outcome::cancelled;
    } catch (const std::exception& e) {
      outcome_ = Outcome::failed;
      message_ = e.what();
    } catch (...) {
      outcome_ = Outcome::failed;
      message_ = "unknown error";
    }
    seconds_ = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    done_.store(true, std::memory_order_release);
  }

  scene::Scene scene_;
  CancelFlag cancel_{false};
  std::atomic<bool> done_{false};
  Outcome outcome_ = Outcome::failed;
  std::string message_;
  std::vector<std::string> warnings_;
  double seconds_ = 0;
  scene::RenderMode mode_ = scene::RenderMode::strands;
  std::thread thread_;  ///< last: starts once every member above exists
};

/// The line after a failed render: the last good picture stays.
void print_not_rendered(const std::string& last) {
  if (last.empty())
    std::printf("watch: not rendered; waiting for a change\n");
  else
    std::printf("watch: not rendered; %s unchanged; waiting for a change\n", last.c_str());
}

/// Reads the scene, watches what it names, and starts its render; on a bad
/// scene prints its error and returns null (the watched files stay as they
/// were, with the scene file).
std::unique_ptr<WatchRender> start_watch_render(const RenderOptions& o, FileWatcher& watcher,
                                                const std::string& last, std::string* announced) {
  try {
    scene::Scene sc = load(o.scene_path);
    // Watched before the render reads any of them, so no change goes unseen.
    Files files;
    files.scene_inputs(o.scene_path, sc);
    std::vector<std::string> paths;
    for (const auto& [path, what] : files.inputs) paths.push_back(path);
    watcher.watch(paths);
    std::string list;
    for (const std::string& p : paths) list += (list.empty() ? "" : ", ") + p;
    if (list != *announced)
      std::printf("watch: watching %s%s\n", list.c_str(),
                  watcher.notified() ? "" : " (polling: no inotify)");
    *announced = list;
    apply_render_options(sc, o);
    apply_preview_settings(sc.render, o);
    check_render_outputs(o.scene_path, sc);
    return std::make_unique<WatchRender>(std::move(sc));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "tressel: error: %s\n", e.what());
    print_not_rendered(last);
    return nullptr;
  }
}

/// Prints how a render ended; returns true if it wrote its picture.
bool report(const WatchRender& job, std::string* last) {
  for (const std::string& w : job.warnings())
    std::fprintf(stderr, "tressel: warning: %s\n", w.c_str());
  switch (job.outcome()) {
    case WatchRender::Outcome::rendered: {
      const scene::RenderSettings& r = job.scene().render;
      const scene::PixelBounds& b = r.pixel_bounds;
      char tile[96] = "";
      if (!b.whole())
        std::snprintf(tile, sizeof tile, "pixels [%d, %d) x [%d, %d) of ", b.x0, b.x1, b.y0, b.y1);
      std::printf("watch: rendered %s in %.2f s (%s%d x %d, %d spp, %s)\n", job.message().c_str(),
                  job.seconds(), tile, r.width, r.height, r.spp,
                  scene::render_mode_names()[size_t(job.mode())].c_str());
      *last = job.message();
      return true;
    }
    case WatchRender::Outcome::cancelled:
      std::printf("watch: abandoned the render in flight (a newer change)\n");
      return false;
    default:
      std::fprintf(stderr, "tressel: error: %s\n", job.message().c_str());
      print_not_rendered(*last);
      return false;
  }
}

/// `tressel render --watch SCENE`: renders now and after every change to the
/// scene or the files it names, until SIGINT/SIGTERM (exit 130/143) or
/// --watch-count pictures (exit 0).
int cmd_watch(const RenderOptions& o) {
  if (o.scene_path.empty())
    throw InputError(
        "render --watch: give the scene file to watch (the built-in default "
        "scene never changes)");
  if (!o.output.empty()) check_output_path(o.output);
  std::setvbuf(stdout, nullptr, _IOLBF, 0);  // each line as it happens, into a pipe too
  FileWatcher watcher;
  watcher.watch({o.scene_path});
  std::unique_ptr<WatchRender> job;
  std::string last;       // what the last good render wrote
  std::string announced;  // the files last said to be watched
  int pictures = 0;
  bool due = true;  // the first render, at once
  while (true) {
    if (due) {
      due = false;
      job = start_watch_render(o, watcher, last, &announced);
    }
    if (watcher.wait(job ? 20 : 1000)) {
      if (job) job->cancel();  // a newer change: abandon the render in flight
      watcher.settle(kSettleMs, kSettleMaxMs);
      due = true;
    }
    if (job && (due || job->done())) {
      job->join();
      pictures += report(*job, &last);
      job.reset();
      if (o.watch_count > 0 && pictures >= o.watch_count) return 0;
    }
  }
}

int cmd_info(const std::string& path, bool timing) {
  scene::Scene sc = load(path);
  accel::Device device(sc.render.threads);
  scene::Model model = scene::build_model(sc, device);
  const scalp::Scalp& s = model.scalp;
  print_warnings(model);
  std::printf("scene           %s\n", sc.source.c_str());
  std::printf(
      "image           %d x %d, %d spp, mode %s%s\n", sc.render.width, sc.render.height,
      sc.render.spp, scene::render_mode_names()[size_t(sc.render.mode)].c_str(),
      sc.camera.orbit.frames > 0
          ? (", " + std::to_string(sc.camera.orbit.frames) + " frames (camera.orbit)").c_str()
          : "");
  std::printf("head triangles  %zu\n", model.head.triangles.size());
  print_head_fit(sc, model);
  std::printf("scalp quads     %zu (%s), %zu grow hair\n", s.sphere.quads.size(),
              s.sphere.n ? ("n = " + std::to_string(s.sphere.n)).c_str() : "from OBJ",
              s.hair_quads.size());
  size_t bald = 0;
  for (uint8_t b : s.no_hair) bald += b;
  std::printf("NoHair vertices %zu\n", bald);
  std::printf("groups          %zu\n", s.groups.size());
  std::printf("  %-18s %9s %6s %12s %12s %8s %8s\n", "name", "rows x cols", "hair", "area min",
              "area max", "aspect", "max");
  for (size_t gi = 0; gi < s.groups.size(); ++gi) {
    const scalp::GroupArray& g = s.groups[gi];
    float amin = INFINITY, amax = 0, asum = 0, xmax = 0;
    size_t hair = 0;
    for (uint32_t q : g.quads) {
      bool grows = std::binary_search(s.hair_quads.begin(), s.hair_quads.end(), q);
      if (!grows) continue;
      ++hair;
      float a = s.quad_area(q), x = s.quad_aspect(q);
      amin = std::min(amin, a), amax = std::max(amax, a), asum += x, xmax = std::max(xmax, x);
    }
    char dims[32];
    std::snprintf(dims, sizeof dims, "%d x %d", g.rows, g.cols);
    if (hair)
      std::printf("  %-18s %11s %6zu %12.5f %12.5f %8.2f %8.2f\n", g.name.c_str(), dims, hair, amin,
                  amax, asum / hair, xmax);
    else
      std::printf("  %-18s %11s %6zu %12s %12s %8s %8s\n", g.name.c_str(), dims, hair, "-", "-",
                  "-", "-");
  }
  std::printf("hair quads      %zu\n", s.hair_quads.size());
  std::printf("curly volumes   %zu\n", model.styled.volumes.size());
  std::printf("hairs           %zu%s\n", model.strands.size(),
              sc.hair_file.path.empty() ? "" : " (from the hair file)");
  std::printf("curve segments  %zu\n", model.strands.segments());
  std::printf(
      "straight texels %zu (render.texel.tolerance %g, tip_tolerance %g, root_tolerance %g)\n",
      hair::straight_texels(model.styled, model.strands, scene::texel_params(sc)).size(),
      sc.render.texel.tolerance, sc.render.texel.tip_tolerance, sc.render.texel.root_tolerance);
  if (timing) {
    std::printf("modeling time   %.3f s\n", model.total_seconds());
    for (const style::PhaseTime& p : model.phases)
      std::printf("  %-26s %8.3f s\n", p.name.c_str(), p.seconds);
  }
  return 0;
}

int cmd_export(const std::string& path, const std::string& out, int samples) {
  if (out.empty())
    throw InputError(
        "export: give -o FILE (.hair, .usda, .ply, .txt, .pbrt, .volumes.obj, .texels.obj, "
        ".head.obj)");
  hair::Format format = hair::format_for(out);
  check_writable(out);
  scene::Scene sc = load(path);
  Files files;
  files.scene_inputs(path, sc);
  files.outputs.push_back(out);
  files.check();
  accel::Device device(sc.render.threads);
  scene::Model model = scene::build_model(sc, device);
  if ((format == hair::Format::volumes_obj || format == hair::Format::texels_obj) &&
      model.styled.volumes.empty())
    throw InputError("export " + out +
                     ": the scene's hair comes from a file and has no curly volumes");
  if (format == hair::Format::head_obj) {
    hair::write_mesh_obj(out, model.head);
    std::printf("wrote %s: the head, %zu vertices, %zu triangles\n", out.c_str(),
                model.head.positions.size(), model.head.triangles.size());
  } else if (format == hair::Format::volumes_obj) {
    hair::write_volumes_obj(out, model.styled, samples);
    std::printf("wrote %s: %zu curly volumes\n", out.c_str(), model.styled.volumes.size());
  } else if (format == hair::Format::texels_obj) {
    auto texels = hair::straight_texels(model.styled, model.strands, scene::texel_params(sc));
    hair::write_texels_obj(out, texels);
    std::printf("wrote %s: %zu straight texels from %zu volumes\n", out.c_str(), texels.size(),
                model.styled.volumes.size());
  } else {
    hair::write_strands(out, format, model.strands, samples);
    std::printf("wrote %s: %zu hairs, %zu Bezier segments\n", out.c_str(), model.strands.size(),
                model.strands.segments());
  }
  return 0;
}

struct DiffOptions {
  std::string a, b, out;
  float blur = 0, threshold = 0.02f;
  double fail_rmse = -1, fail_fraction = -1;
  int tile = 0;                  ///< --tiles: tile size in pixels (0: no tile comparison)
  double tile_threshold = 0.03;  ///< --tile-threshold: a tile's mean |a - b| counted as 'over'
  int fail_tiles = -1;           ///< --fail-tiles: most tiles allowed over (-1: not given)
  bool list_tiles = false;       ///< --list-tiles: print every tile over the threshold
};

/// Compares two images (RGB) with OpenImageIO; exit 0 within the limits, 4 beyond them.
/// With --tiles, at most --fail-tiles tiles (none by default) may have a mean absolute RGB
/// difference over --tile-threshold (0.03 by default), beside any other limit given.
/// Without --tiles, --fail-rmse or --fail-fraction, the limit is that no pixel differs by
/// more than --threshold (0.02 by default) in any channel.
int cmd_diff(const DiffOptions& o) {
  image::check_available();
  if (!o.out.empty()) {
    check_output_path(o.out);
    Files files;
    files.input(o.a, "the first image");
    files.input(o.b, "the second image");
    files.outputs.push_back(o.out);
    files.check();
  }
  Image a = image::read_image(o.a), b = image::read_image(o.b);
  int channels = std::min({3, a.nchannels(), b.nchannels()});
  if (o.tile > a.width || o.tile > a.height)
    throw InputError("diff --tiles " + std::to_string(o.tile) + ": larger than the images (" +
                     std::to_string(a.width) + " x " + std::to_string(a.height) + ")");
  if (o.tile > 0 && channels < 3)
    throw InputError("diff --tiles compares R, G and B: " + (a.nchannels() < 3 ? o.a : o.b) +
                     " has " + std::to_string(std::min(a.nchannels(), b.nchannels())) +
                     " channel(s)");
  image::Comparison c = image::compare(a, b, channels, o.threshold, o.blur);
  std::printf("compared %s and %s: %d x %d, %d channels", o.a.c_str(), o.b.c_str(), a.width,
              a.height, channels);
  if (o.blur > 0) std::printf(", blurred by %g px", o.blur);
  std::printf("\n");
  std::printf(
      "  mean error      %.6g\n  max error       %.6g\n  RMSE            %.6g\n  PSNR            "
      "%.2f dB\n",
      c.mean_error, c.max_error, c.rmse, c.psnr);
  std::printf("  over %-10g %.4f%% of pixels\n", o.threshold, 100 * c.fraction_over);
  image::TileComparison t;
  if (o.tile > 0) {
    t = image::compare_tiles(a, b, o.blur, o.tile, o.tile_threshold);
    std::printf(
        "  tiles %d x %d px  %d of %d with a mean |a - b| over %g; worst %.4f (a - b %+.4f) at "
        "(%d, %d)\n",
        o.tile, o.tile, t.over, t.tiles, o.tile_threshold, t.worst, t.worst_signed, t.worst_x,
        t.worst_y);
    if (o.list_tiles)
      for (const image::TileComparison::Tile& k : t.over_tiles)
        std::printf("    tile at (%d, %d): %.4f (a - b %+.4f)\n", k.x, k.y, k.mean, k.mean_signed);
  }
  if (!o.out.empty()) {
    Image d(a.width, a.height, {"R", "G", "B"});
    for (int y = 0; y < a.height; ++y)
      for (int x = 0; x < a.width; ++x)
        for (int k = 0; k < 3; ++k) {
          int ch = std::min(k, channels - 1);
          d.pixel(x, y)[k] = std::fabs(a.pixel(x, y)[ch] - b.pixel(x, y)[ch]);
        }
    image::write_exr(o.out, d);
    std::printf("wrote %s (absolute difference)\n", o.out.c_str());
  }
  // With --tiles, its limit always applies: at most --fail-tiles tiles over (none by
  // default). Without any limit given, no pixel may be over --threshold.
  const bool pixel_default = o.fail_rmse < 0 && o.fail_fraction < 0 && o.tile == 0;
  const double fail_fraction = pixel_default ? 0.0 : o.fail_fraction;
  const int fail_tiles = std::max(o.fail_tiles, 0);
  const bool tiles_fail = o.tile > 0 && t.over > fail_tiles;
  const bool fail = (o.fail_rmse >= 0 && c.rmse > o.fail_rmse) ||
                    (fail_fraction >= 0 && c.fraction_over > fail_fraction) || tiles_fail;
  if (tiles_fail)
    std::printf(
        "FAIL: %d of %d tiles differ by more than %g (at most %d may; loosen it with "
        "--tile-threshold or --fail-tiles)\n",
        t.over, t.tiles, o.tile_threshold, fail_tiles);
  else if (fail && pixel_default)
    std::printf(
        "FAIL: %.4f%% of pixels differ by more than %g (the default limit: none may; loosen "
        "it with --threshold, --fail-fraction or --fail-rmse)\n",
        100 * c.fraction_over, o.threshold);
  else if (fail)
    std::printf("FAIL: beyond the given limits\n");
  return fail ? 4 : 0;
}

int cmd_scalp(const std::string& path, const std::string& obj_out, const std::string& image_out) {
  scene::Scene sc = load(path);
  if (obj_out.empty() && image_out.empty())
    throw InputError("scalp: give -o SCALP.obj and/or --image GROUPS.exr");
  Files files;
  files.scene_inputs(path, sc);
  if (!obj_out.empty()) {
    check_writable(obj_out);
    files.outputs.push_back(obj_out);
  }
  if (!image_out.empty()) {
    check_output_path(image_out);
    image::check_available();
    check_writable(image::preview_path(image_out));
    files.outputs.push_back(image_out);
    files.outputs.push_back(image::preview_path(image_out));
  }
  files.check();
  // The OBJ, the EXR and its preview are renamed together: all or nothing.
  AtomicOutputs outputs;
  accel::Device device(sc.render.threads);
  scene::Model model = scene::build_model(sc, device, scene::Stage::scalp);
  const scalp::Scalp& s = model.scalp;
  print_warnings(model);
  if (!obj_out.empty()) {
    scalp::write_scalp_obj(obj_out, s, &outputs);
  }
  if (!image_out.empty()) {
    Image img = still::scalp_picture(sc, s, device);
    image::write_exr(image_out, img, &outputs);
    image::write_png_preview(image::preview_path(image_out), img, sc.render.exposure, &outputs);
  }
  outputs.commit();
  if (!obj_out.empty())
    std::printf("wrote %s: %zu vertices, %zu quads, %zu groups\n", obj_out.c_str(),
                s.positions.size(), s.sphere.quads.size(), s.groups.size());
  if (!image_out.empty())
    std::printf("wrote %s and %s\n", image_out.c_str(), image::preview_path(image_out).c_str());
  return 0;
}

}  // namespace

/// A number option's check: CLI::Range lets NaN through (every comparison with it is false).
const CLI::Validator kFinite(
    [](std::string& v) {
      double x = std::strtod(v.c_str(), nullptr);
      return std::isfinite(x) ? std::string() : "must be a finite number (got " + v + ")";
    },
    "FINITE");

/// The `render` command and its options, filling `ro`; `*mode` is its --mode option.
CLI::App* add_render_command(CLI::App& app, RenderOptions& ro, CLI::Option** mode) {
  auto* render = app.add_subcommand("render", "Render a still to EXR (plus a PNG preview).");
  render
      ->add_option("scene", ro.scene_path, "Scene file (JSON); omitted: the built-in default scene")
      ->check(CLI::ExistingFile);
  render->add_option("-o,--output", ro.output,
                     "Output EXR path (default: the scene's output.path)");
  render->add_option("--spp", ro.spp, "Samples per pixel, 1..4096")->check(CLI::Range(1, 4096));
  render->add_option("--width", ro.width, "Image width in pixels, 1..16384")
      ->check(CLI::Range(1, 16384));
  render->add_option("--height", ro.height, "Image height in pixels, 1..16384")
      ->check(CLI::Range(1, 16384));
  render->add_option("--threads", ro.threads, "Worker threads, 0 = all cores (0..1024)")
      ->check(CLI::Range(0, 1024));
  *mode =
      render->add_option("--mode", ro.mode,
                         "strands (ray-traced curves), texels (ray-marched volumetric texels) or "
                         "raster (OpenGL prisms); default: the scene's render.mode");
  render->add_option("--pixel-bounds", ro.pixel_bounds,
                     "Render only pixels [x0, x1) x [y0, y1) of the frame, given as x0,x1,y0,y1 "
                     "(a tile: the EXR's data window is the tile, its display window the frame)");
  render
      ->add_option("--frame", ro.frame,
                   "Frame K of the scene's camera.orbit (0..frames-1); output names take the "
                   "frame number (#### or %04d in -o, else .NNNN before .exr)")
      ->check(CLI::Range(0, 1000000));
  render->add_option(
      "--layers", ro.layers,
      "Compositing layers in the EXR besides R G B A Z coverage: all, or a list "
      "of diffuse,specular,ambient,background,shadow,tangent,group_id,cryptomatte (strands "
      "mode); default: the scene's output.layers");
  render->add_flag("-q,--quiet", ro.quiet, "No progress line and no stats");
  render->add_flag("--no-preview", ro.no_preview, "Do not write the PNG preview");
  render->add_flag("--dry-run", ro.dry_run,
                   "Check the scene and options, print the output path (\"output PATH\") and "
                   "the frame size (\"frame W H\"), and render nothing");
  auto* watch_flag = render->add_flag(
      "--watch", ro.watch,
      "Re-render at preview settings (at most 4 spp and 512 pixels on the long side, unless "
      "--spp/--width/--height/--pixel-bounds say otherwise) whenever the scene file or a file it "
      "names "
      "changes; a newer change abandons the render in flight, a bad edit keeps the last "
      "picture. Stop with Ctrl-C");
  render
      ->add_option("--watch-count", ro.watch_count,
                   "With --watch: stop (exit 0) after this many pictures, 1..1000000")
      ->check(CLI::Range(1, 1000000))
      ->needs(watch_flag);

  return render;
}

int main(int argc, char** argv) {
  // Ctrl-C or SIGTERM while writing: the temporary files go, exit 130 or 143.
  remove_temporaries_on_interrupt();
  CLI::App app{"Tressel: hairstyles from curly volumetric textures, ray traced with Embree."};
  app.set_version_flag("--version", std::string("tressel ") + TRESSEL_VERSION);
  app.require_subcommand(1);

  RenderOptions ro;
  CLI::Option* mode_opt = nullptr;
  auto* render = add_render_command(app, ro, &mode_opt);

  auto* def = app.add_subcommand("default-scene",
                                 "Print the built-in default scene as a scene file to start from.");
  std::string scalp_path, scalp_obj, scalp_image;
  auto* scalp_cmd = app.add_subcommand(
      "scalp",
      "Write the projected scalp with its groups as an OBJ, and/or a picture of the grouping.");
  scalp_cmd->add_option("scene", scalp_path, "Scene file; omitted: the built-in default")
      ->check(CLI::ExistingFile);
  scalp_cmd->add_option("-o,--output", scalp_obj,
                        "Scalp OBJ to write (groups as g, NoHair as its own group)");
  scalp_cmd->add_option("--image", scalp_image,
                        "EXR (plus PNG) of the scalp quads coloured by group, NoHair dark");
  std::string export_path, export_out;
  int export_samples = 8;
  auto* export_cmd =
      app.add_subcommand("export",
                         "Write the hair for other tools, chosen by extension: .hair (cyHair), "
                         ".usda, .ply, .txt (Mitsuba 3), .pbrt, .volumes.obj, .texels.obj; or the "
                         "head as placed, .head.obj.");
  export_cmd->add_option("scene", export_path, "Scene file; omitted: the built-in default")
      ->check(CLI::ExistingFile);
  export_cmd->add_option("-o,--output", export_out, "File to write")->required();
  export_cmd
      ->add_option(
          "--samples", export_samples,
          "Polyline points per Bezier segment (.hair) or sections per volume (.volumes.obj), 1..64")
      ->check(CLI::Range(1, 64));
  DiffOptions dopt;
  auto* diff = app.add_subcommand("diff",
                                  "Compare two images (RGB): mean/max error, RMSE, PSNR, pixels "
                                  "over a threshold; exit 4 if given limits fail.");
  diff->add_option("a", dopt.a, "First image")->required()->check(CLI::ExistingFile);
  diff->add_option("b", dopt.b, "Second image")->required()->check(CLI::ExistingFile);
  diff->add_option("--blur", dopt.blur, "Gaussian blur radius in pixels before comparing, 0..64")
      ->check(kFinite)
      ->check(CLI::Range(0.0, 64.0));
  diff->add_option("--threshold", dopt.threshold, "Per-pixel error counted as 'over', 0..1e6")
      ->check(kFinite)
      ->check(CLI::Range(0.0, 1e6));
  diff->add_option("--fail-rmse", dopt.fail_rmse, "Exit 4 if the RMSE is above this")
      ->check(kFinite)
      ->check(CLI::Range(0.0, 1e6));
  diff->add_option("--fail-fraction", dopt.fail_fraction,
                   "Exit 4 if more than this fraction of pixels is over the threshold, 0..1")
      ->check(kFinite)
      ->check(CLI::Range(0.0, 1.0));
  diff->add_option("--tiles", dopt.tile,
                   "Also compare tile by tile: the mean absolute RGB difference of each N x N "
                   "tile (after --blur; the tiles at the right and bottom edges may be "
                   "narrower); exit 4 if more than --fail-tiles (default 0) are over "
                   "--tile-threshold, 1..16384")
      ->check(CLI::Range(1, 16384));
  diff->add_option("--tile-threshold", dopt.tile_threshold,
                   "A tile's mean difference counted as 'over', 0..1e6 (default 0.03)")
      ->check(kFinite)
      ->check(CLI::Range(0.0, 1e6))
      ->needs("--tiles");
  diff->add_option("--fail-tiles", dopt.fail_tiles,
                   "With --tiles: exit 4 if more than this many tiles are over the tile "
                   "threshold (default 0)")
      ->check(CLI::Range(0, 1 << 30))
      ->needs("--tiles");
  diff->add_flag("--list-tiles", dopt.list_tiles,
                 "With --tiles: print every tile over the tile threshold (its top left pixel, "
                 "its mean |a - b| and its mean a - b), the largest first")
      ->needs("--tiles");
  diff->add_option("-o,--output", dopt.out, "Write the absolute difference as EXR");
  std::string info_path;
  bool info_timing = false;
  auto* info = app.add_subcommand("info", "Model a scene and print its counts.");
  info->add_option("scene", info_path, "Scene file; omitted: the built-in default")
      ->check(CLI::ExistingFile);
  info->add_flag("--timing", info_timing,
                 "Also print the time of every modeling phase (head, scalp, each style phase, "
                 "hair)");

  // CLI11 answers an unknown command or option before the command with only
  // "A subcommand is required": say what was wrong and what there is.
  if (argc > 1) {
    const std::string first = argv[1];
    std::string commands;
    bool known = false;
    for (const CLI::App* sub : app.get_subcommands({})) {
      commands += (commands.empty() ? "" : ", ") + sub->get_name();
      known |= sub->get_name() == first;
    }
    const bool flag = first == "-h" || first == "--help" || first == "--version";
    if (!known && !flag) {
      std::fprintf(stderr, "tressel: error: unknown %s '%s' (commands: %s; see tressel --help)\n",
                   first[0] == '-' ? "option" : "command", first.c_str(), commands.c_str());
      return 2;
    }
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  ro.mode_given = mode_opt->count() > 0;
  try {
    if (*render) return ro.watch ? cmd_watch(ro) : cmd_render(ro);
    if (*def) {
      std::cout << scene::default_scene_json();
      return 0;
    }
    if (*info) return cmd_info(info_path, info_timing);
    if (*scalp_cmd) return cmd_scalp(scalp_path, scalp_obj, scalp_image);
    if (*export_cmd) return cmd_export(export_path, export_out, export_samples);
    if (*diff) return cmd_diff(dopt);
  } catch (const InputError& e) {
    std::fprintf(stderr, "tressel: error: %s\n", e.what());
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "tressel: error: %s\n", e.what());
    return 3;
  }
  return 0;
}
