// Ambient-occlusion quality on real LAMMPS scenes: osao's ambient factor in each AO mode, and
// LAMMPS `dump image ... ssao yes`'s, scored per pixel against the unbounded ray-traced sky
// visibility of the same spheres (bench/ao_reference's reference_sky), on the same pixels.
// The scenes come from bench/ao_suite.sh (a LAMMPS dump and an ssao on/off pair of `dump image`
// pictures per deck), plus the generated scenes of bench/ao_scenes.h. References are cached.
//
// Usage: ao_suite [--data DIR] [--cache DIR] [--samples N] [--size W H] [--frames N]
//                 [--mode "NAME=WORDS"]...
//                 [--nonperiodic] [--reference-images D] [--pictures DIR] [--no-generated]
//                 [--only-generated] [--molecule FILE]... [--words "WORDS"] [SCENE...]
//        ao_suite --self-test   (the reference against an exact case)
// See docs/benchmarks.md ("AO quality on real LAMMPS decks").
#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "ao_reference.h"
#include "ao_scenes.h"
#include "density_volume.h"
#include "frame/pipeline.h"
#include "splat.h"
#include "stream/image_io.h"
#include "stream/image_stream.h"
#include "tools/particle_file.h"

namespace fs = std::filesystem;

namespace {

using Clock = std::chrono::steady_clock;
constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

struct Mode {
  std::string name;
  std::vector<std::string> words;  // osao settings on top of the defaults
};

struct Options {
  std::string data, cache, pictures;
  int samples = 256;
  double image_reach = 0;     // > 0: the reference adds periodic images within this of each face
  int width = 0, height = 0;  // 0: the scene's own size
  int frames = 1;             // timed frames per mode (the median is reported)
  std::vector<Mode> modes;
  bool nonperiodic = false, generated = true, real = true;
  std::vector<std::string> only;
  std::vector<std::string> molecules;  // --molecule: particle files (with bonds: a data file)
  std::vector<std::string> words;      // --words: settings for every scene and its reference
};

// One scene: particles, box, camera words, and LAMMPS's ssao factor when there is one.
struct Scene {
  std::string name;
  osao::ParticleFrame frame;
  std::vector<std::string> camera;  // osao settings words: size, view, zoom
  std::vector<float> ssao;          // LAMMPS's ambient factor per pixel (rows from the top)
  int ssao_width = 0, ssao_height = 0;
};

[[noreturn]] void usage(const std::string& why) {
  std::fprintf(stderr,
               "ao_suite: %s\nusage: ao_suite [--data DIR] [--cache DIR] [--samples N] "
               "[--size W H] [--frames N] [--mode \"NAME=keyword value ...\"]... [--nonperiodic] "
               "[--reference-images D] "
               "[--pictures DIR] [--no-generated] [--only-generated] [--molecule FILE]... "
               "[--words \"WORDS\"] [SCENE...]\n",
               why.c_str());
  std::exit(2);
}

std::vector<std::string> split_words(const std::string& s) {
  std::istringstream in(s);
  std::vector<std::string> w;
  for (std::string t; in >> t;) w.push_back(t);
  return w;
}

int positive(const char* flag, const char* v) {
  char* end = nullptr;
  long n = std::strtol(v, &end, 10);
  if (!end || *end || n < 1 || n > 1 << 20)
    usage(std::string(flag) + " takes a positive integer, got '" + v + "'");
  return int(n);
}

Options parse(int argc, char** argv) {
  Options o;
  if (const char* d = std::getenv("OSAO_AO_SUITE_DATA")) o.data = d;
  auto value = [&](int& i) -> const char* {
    if (i + 1 >= argc) usage(std::string(argv[i]) + " needs a value");
    return argv[++i];
  };
  for (int i = 1; i < argc; ++i) {
    std::string a = argv[i];
    if (a == "--data") {
      o.data = value(i);
    } else if (a == "--cache") {
      o.cache = value(i);
    } else if (a == "--pictures") {
      o.pictures = value(i);
    } else if (a == "--samples") {
      o.samples = positive("--samples", value(i));
    } else if (a == "--frames") {
      o.frames = positive("--frames", value(i));
    } else if (a == "--size") {
      o.width = positive("--size", value(i));
      o.height = positive("--size", value(i));
    } else if (a == "--mode") {
      std::string m = value(i);
      size_t eq = m.find('=');
      if (eq == 0 || eq == std::string::npos)
        usage("--mode takes NAME=keyword value ..., got '" + m + "'");
      o.modes.push_back({m.substr(0, eq), split_words(m.substr(eq + 1))});
    } else if (a == "--reference-images") {
      const char* v = value(i);
      char* end = nullptr;
      o.image_reach = std::strtod(v, &end);
      if (!end || *end || !(o.image_reach > 0) || !std::isfinite(o.image_reach))
        usage(std::string("--reference-images takes a positive distance, got '") + v + "'");
    } else if (a == "--molecule") {
      o.molecules.push_back(value(i));
    } else if (a == "--words") {
      o.words = split_words(value(i));
    } else if (a == "--nonperiodic") {
      o.nonperiodic = true;
    } else if (a == "--no-generated") {
      o.generated = false;
    } else if (a == "--only-generated") {
      o.real = false;
    } else if (!a.empty() && a[0] == '-') {
      usage("unknown option '" + a + "'");
    } else {
      o.only.push_back(a);
    }
  }
  if (o.modes.empty()) o.modes = {{"fragment", {"ao", "fragment"}}, {"vertex", {"ao", "vertex"}}};
  if (o.cache.empty()) o.cache = o.data.empty() ? "/tmp/osao-ao-suite-cache" : o.data + "/cache";
  return o;
}

// scene.txt: "key value..." lines; the camera line holds osao/dump-image words.
std::map<std::string, std::string> read_scene_file(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot open " + path + " (run bench/ao_suite.sh DIR first)");
  std::map<std::string, std::string> kv;
  for (std::string line; std::getline(in, line);) {
    size_t sp = line.find(' ');
    if (sp != std::string::npos) kv[line.substr(0, sp)] = line.substr(sp + 1);
  }
  return kv;
}

std::vector<uint8_t> read_rgb(const std::string& path, int& w, int& h) {
  auto in = OIIO::ImageInput::open(path);
  if (!in) throw std::runtime_error("cannot read " + path + ": " + OIIO::geterror());
  const OIIO::ImageSpec& spec = in->spec();
  w = spec.width, h = spec.height;
  std::vector<uint8_t> px(size_t(w) * h * 3);
  if (!in->read_image(0, 0, 0, 3, OIIO::TypeDesc::UINT8, px.data()))
    throw std::runtime_error("cannot read " + path + ": " + in->geterror());
  return px;
}

// LAMMPS's ambient factor (1 - ao) from `dump image` pictures of white atoms with and without
// `ssao yes`. Without ssao a pixel is floor(255 min(1, L)) (L: diffuse + specular light); with
// it, the same plus an ambient 0.5 (floor(255 min(1, 0.5 + L))), times (1 - ao), floored again.
// So 1 - ao = (on + 0.5) / min(255, off + 128): exact to about 1/255 where the lit value
// saturates, to 1/128 elsewhere. NaN on the background (black in both).
std::vector<float> ssao_factor(const std::string& dir, int& w, int& h) {
  int w2 = 0, h2 = 0;
  std::vector<uint8_t> on = read_rgb(dir + "/ssao.png", w, h);
  std::vector<uint8_t> off = read_rgb(dir + "/plain.png", w2, h2);
  if (w != w2 || h != h2) throw std::runtime_error(dir + ": ssao.png and plain.png differ in size");
  std::vector<float> f(size_t(w) * h, kNaN);
  for (size_t i = 0; i < f.size(); ++i) {
    double a = 0, b = 0;
    for (int c = 0; c < 3; ++c) a += on[3 * i + c], b += off[3 * i + c];
    a /= 3, b /= 3;
    if (a == 0 && b == 0) continue;
    f[i] = float(std::min(1.0, (a + 0.5) / std::min(255.0, b + 128)));
  }
  return f;
}

Scene load_real(const std::string& data, const std::string& name) {
  const std::string dir = data + "/" + name;
  auto kv = read_scene_file(dir + "/scene.txt");
  Scene s;
  s.name = name;
  osao::ParticleFileReader reader(dir + "/atoms.dump");
  if (!reader.next(s.frame)) throw std::runtime_error(dir + "/atoms.dump holds no frame");
  if (kv["dimension"] == "2") {
    // What fix osao hands osao for a 2-D run (adaptor/lammps/fix_osao.cpp): the atoms lie in
    // z = 0 and the box's z extent, which the dump keeps (colloid's is 10 thick), means nothing.
    auto& box = s.frame.box;
    box.lo[2] = box.hi[2] = 0.5 * (box.lo[2] + box.hi[2]);
    box.periodic[2] = false;
  }
  s.camera = split_words(kv["camera"]);
  s.ssao = ssao_factor(dir, s.ssao_width, s.ssao_height);
  return s;
}

Scene load_generated(const std::string& name) {
  using namespace osao::scenes;
  struct Gen {
    const char* name;
    osao::scenes::Scene (*make)();
    const char* zoom;
  };
  static const Gen gens[] = {{"protein", protein_globule, "1.3"},
                             {"nial", nial_slab_with_void, "1.3"},
                             {"capsid", capsid_shell, "1.3"},
                             {"droplets", droplet_slab, "6.0"}};
  for (const Gen& g : gens) {
    if (name != g.name) continue;
    osao::scenes::Scene gen = g.make();
    Scene s;
    s.name = std::string("gen:") + g.name;
    s.frame.position = gen.position;
    s.frame.type = gen.type;
    s.frame.box = gen.box;
    s.frame.has_box = true;
    s.camera = {"size", "640", "360", "view", "60", "30", "zoom", g.zoom};
    return s;
  }
  throw std::runtime_error("no generated scene '" + name + "'");
}

// A particle file (a LAMMPS data file with its Bonds): the whole box from the default view.
Scene load_molecule(const std::string& path) {
  Scene s;
  s.name = "mol:" + fs::path(path).filename().string();
  osao::ParticleFileReader reader(path);
  if (!reader.next(s.frame)) throw std::runtime_error(path + " holds no frame");
  s.camera = {"size", "640", "360", "view", "60", "30", "zoom", "1.3"};
  return s;
}

const std::vector<std::string> kGenerated = {"protein", "nial", "capsid", "droplets"};

// The scenes to score: every directory of `data` with a scene.txt, then the generated ones.
std::vector<std::string> scene_names(const Options& o) {
  std::vector<std::string> names;
  if (o.real && !o.data.empty()) {
    if (!fs::is_directory(o.data))
      throw std::runtime_error("--data " + o.data +
                               " is not a directory (make it with bench/ao_suite.sh DIR)");
    for (const auto& e : fs::directory_iterator(o.data))
      if (fs::exists(e.path() / "scene.txt")) names.push_back(e.path().filename().string());
    std::sort(names.begin(), names.end());
  }
  if (o.generated)
    for (const auto& g : kGenerated) names.push_back("gen:" + g);
  for (const auto& m : o.molecules) names.push_back("mol:" + m);
  if (o.only.empty()) return names;
  std::vector<std::string> picked;
  for (const auto& w : o.only) {
    auto it = std::find_if(names.begin(), names.end(), [&](const std::string& n) {
      return n == w || n == "gen:" + w || n == "mol:" + w;
    });
    if (it == names.end()) throw std::runtime_error("no scene '" + w + "' in " + o.data);
    picked.push_back(*it);
  }
  return picked;
}

osao::Settings settings_for(const Scene& s, const Options& o, const Mode* mode) {
  osao::Settings st;
  osao::apply_settings(s.camera, st);
  osao::apply_settings(o.words, st);
  if (o.width > 0) st.width = o.width, st.height = o.height;
  if (mode) osao::apply_settings(mode->words, st);
  st.style.shade = osao::ShadeMode::ao;
  st.style.box_outline = false;
  st.ambient_channel = true;
  st.log = "none";
  return st;
}

uint64_t fnv(const void* p, size_t n, uint64_t h) {
  const auto* b = static_cast<const unsigned char*>(p);
  for (size_t i = 0; i < n; ++i) h = (h ^ b[i]) * 0x100000001B3ull;
  return h;
}

// The reference for one seed, from the cache when a file for the same spheres, camera, samples
// and seed is there.
osao::ReferenceAO reference(const Scene& s, const std::vector<osao::Sphere>& spheres,
                            const osao::BondSet& bonds, const osao::Camera& cam, const Options& o,
                            uint32_t seed) {
  uint64_t h = fnv(spheres.data(), spheres.size() * sizeof(osao::Sphere), 0xCBF29CE484222325ull);
  h = fnv(bonds.halves.data(), bonds.halves.size() * sizeof(osao::Bond), h);
  h = fnv(bonds.atoms.data(), bonds.atoms.size() * sizeof(osao::Sphere), h);
  h = fnv(&cam.center, sizeof(cam.center), h);
  h = fnv(&cam.right, sizeof(cam.right), h);
  h = fnv(&cam.up, sizeof(cam.up), h);
  h = fnv(&cam.pixel_size, sizeof(cam.pixel_size), h);
  char key[256];
  std::string base = s.name;
  std::replace(base.begin(), base.end(), ':', '_');
  // Periodic images (--reference-images) are in the name only when asked for.
  char image_tag[48] = "";
  if (o.image_reach > 0) std::snprintf(image_tag, sizeof image_tag, "_img%g", o.image_reach);
  std::snprintf(key, sizeof key, "%s_%dx%d_s%d_seed%u%s_%016llx.f32", base.c_str(), cam.width,
                cam.height, o.samples, seed, image_tag, (unsigned long long)h);
  const fs::path file = fs::path(o.cache) / key;
  const size_t n = size_t(cam.width) * cam.height;
  osao::ReferenceAO ref;
  std::ifstream in(file, std::ios::binary);
  if (in) {
    ref.ambient.resize(n);
    in.read(reinterpret_cast<char*>(&ref.seconds), sizeof ref.seconds);
    in.read(reinterpret_cast<char*>(ref.ambient.data()), std::streamsize(n * sizeof(float)));
    if (in) return ref;
  }
  std::vector<osao::Sphere> images;
  if (o.image_reach > 0) images = osao::with_periodic_images(spheres, s.frame.box, o.image_reach);
  if (!bonds.empty()) {  // with the cylinders: no periodic images
    ref = osao::reference_sky_bonded(spheres, bonds, cam, o.samples, seed);
  } else {
    ref = osao::reference_sky(spheres, cam, o.samples, seed, o.image_reach > 0 ? &images : nullptr);
  }
  fs::create_directories(o.cache);
  const fs::path tmp = file.string() + ".tmp";
  std::ofstream out(tmp, std::ios::binary);
  out.write(reinterpret_cast<const char*>(&ref.seconds), sizeof ref.seconds);
  out.write(reinterpret_cast<const char*>(ref.ambient.data()), std::streamsize(n * sizeof(float)));
  out.close();
  if (!out) throw std::runtime_error("cannot write the reference cache " + tmp.string());
  fs::rename(tmp, file);
  return ref;
}

osao::FrameImage grey(const std::vector<float>& ambient, int w, int h) {
  osao::FrameImage im;
  im.width = w, im.height = h;
  im.rgba.assign(size_t(w) * h * 4, 255);
  for (size_t i = 0; i < ambient.size(); ++i) {
    float a = ambient[i];
    uint8_t v = std::isfinite(a) ? uint8_t(std::lround(255 * std::clamp(a, 0.0f, 1.0f))) : 0;
    im.rgba[4 * i] = im.rgba[4 * i + 1] = im.rgba[4 * i + 2] = v;
  }
  return im;
}

osao::FrameImage beside(const std::vector<osao::FrameImage>& parts) {
  osao::FrameImage out;
  out.height = parts[0].height;
  for (const auto& p : parts) out.width += p.width + 4;  // a 4-pixel gap after each
  out.rgba.assign(size_t(out.width) * out.height * 4, 96);
  int x0 = 0;
  for (const auto& p : parts) {
    for (int y = 0; y < p.height; ++y)
      std::copy_n(&p.rgba[size_t(y) * p.width * 4], p.width * 4,
                  &out.rgba[(size_t(y) * out.width + x0) * 4]);
    x0 += p.width + 4;
  }
  return out;
}

// Warns when a picture covers other pixels than the reference does (more than 2 % of the
// reference's): a camera that does not match, such as a 2-D deck without `up 0 1 0`.
void check_coverage(const std::vector<float>& a, const std::vector<float>& ref,
                    const std::string& what) {
  size_t differ = 0, covered = 0;
  for (size_t i = 0; i < ref.size(); ++i) {
    covered += std::isfinite(ref[i]);
    differ += std::isfinite(ref[i]) != std::isfinite(a[i]);
  }
  if (double(differ) > 0.02 * double(covered))
    std::fprintf(stderr, "ao_suite: warning: %s covers %zu pixels other than the reference's %zu\n",
                 what.c_str(), differ, covered);
}

struct Score {
  double r = NAN, err = NAN, ms = NAN;
};

struct Row {
  std::string name;
  size_t particles = 0;
  double ref_s = 0, noise_r = NAN, noise_err = NAN;
  std::vector<Score> modes;
  Score ssao;
};

double median(std::vector<double> v);

// osao's ambient factor for one mode, and its frame time: the median of `frames` frames after
// a warm-up frame (shader compilation).
std::vector<float> render_mode(const Scene& s, const Options& o, const Mode& m, double& ms) {
  osao::Settings st = settings_for(s, o, &m);
  osao::ParticleView view = osao::particle_view(s.frame);
  osao::Box box = s.frame.box;
  if (o.nonperiodic) box.periodic = {false, false, false};
  osao::FramePipeline pipeline(st);
  pipeline.render(view, &box);
  std::vector<double> times, pack;
  const osao::FrameImage* im = nullptr;
  for (int f = 0; f < o.frames; ++f) {
    auto t = Clock::now();
    im = &pipeline.render(view, &box);
    times.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t).count());
    pack.push_back(pipeline.times().pack);
  }
  ms = median(times);
  if (view.bonds.count)
    std::fprintf(stderr, "%s %s: pack (spheres, bonds, splat) %.3f ms, median of %d\n",
                 s.name.c_str(), m.name.c_str(), median(pack), o.frames);
  return im->ambient;
}

Row score_scene(const Scene& s, const Options& o) {
  osao::Settings st = settings_for(s, o, nullptr);
  std::vector<osao::Sphere> spheres;
  osao::pack_spheres(osao::particle_view(s.frame), st.appearance, spheres, nullptr, 1, nullptr,
                     &s.frame.box);
  osao::BondSet bonds;  // the half bonds pack_bonds makes, where `bond` draws them
  if (st.appearance.bonds.draw)
    osao::pack_bonds(osao::particle_view(s.frame), st.appearance, bonds, &s.frame.box);
  osao::Camera cam = osao::make_camera(st.view, s.frame.box, st.width, st.height);
  osao::ReferenceAO ref = reference(s, spheres, bonds, cam, o, 1);
  osao::ReferenceAO ref2 = reference(s, spheres, bonds, cam, o, 2);
  Row row;
  row.name = s.name;
  row.particles = spheres.size();
  row.ref_s = ref.seconds;
  row.noise_r = osao::pearson(ref.ambient, ref2.ambient);
  row.noise_err = osao::mean_abs_error(ref.ambient, ref2.ambient);
  std::vector<osao::FrameImage> pictures{grey(ref.ambient, cam.width, cam.height)};
  // With bonds: what the cylinders change, on the pixels that show the same sphere surface with
  // and without them (the same rays: the difference is the cylinders' occlusion alone), and what
  // a mode with `bond_ao` changes against the mode before it (the same without bond_ao).
  std::vector<float> ref_delta, first;
  if (!bonds.empty()) {
    osao::ReferenceAO ref0 = osao::reference_sky(spheres, cam, o.samples, 1);
    // The cache keeps no depth: one ray a pixel gives it.
    const std::vector<float> depth = osao::reference_sky_bonded(spheres, bonds, cam, 1, 1).depth;
    ref_delta.assign(ref.ambient.size(), kNaN);
    for (size_t i = 0; i < ref_delta.size(); ++i)
      if (std::isfinite(ref.ambient[i]) && std::isfinite(ref0.ambient[i]) &&
          std::abs(depth[i] - ref0.depth[i]) < 1e-4f)
        ref_delta[i] = ref.ambient[i] - ref0.ambient[i];
  }
  if (!bonds.empty()) {  // the splats alone, least of 21, in a fresh volume over the box
    double mean_r = 0;
    for (const osao::Sphere& x : spheres) mean_r += x.radius / double(spheres.size());
    osao::DensityVolume v;
    v.grid = osao::make_volume_grid(s.frame.box, mean_r);
    osao::SplatScratch scratch;
    double atoms = 1e300, halves = 1e300;
    for (int k = 0; k < 21; ++k) {
      v.density.assign(v.grid.size(), 0.0f);
      auto t = Clock::now();
      osao::splat_spheres(spheres, v, 1, scratch);
      auto t2 = Clock::now();
      osao::splat_bonds(bonds, v, 1);
      auto t3 = Clock::now();
      atoms = std::min(atoms, std::chrono::duration<double, std::milli>(t2 - t).count());
      halves = std::min(halves, std::chrono::duration<double, std::milli>(t3 - t2).count());
    }
    std::fprintf(stderr, "%s: splat_spheres (%zu) %.3f ms, splat_bonds (%zu halves) %.3f ms\n",
                 s.name.c_str(), spheres.size(), atoms, bonds.halves.size(), halves);
  }
  for (const Mode& m : o.modes) {
    Score sc;
    std::vector<float> a = render_mode(s, o, m, sc.ms);
    const bool bond_ao = std::count(m.words.begin(), m.words.end(), "bond_ao");
    if (!ref_delta.empty() && bond_ao && !first.empty()) {
      std::vector<float> d(a.size(), kNaN);
      double n = 0, sr = 0, sd = 0;
      for (size_t i = 0; i < a.size(); ++i)
        if (std::isfinite(ref_delta[i]) && std::isfinite(a[i]) && std::isfinite(first[i]))
          d[i] = a[i] - first[i], n += 1, sr += ref_delta[i], sd += d[i];
      std::fprintf(stderr,
                   "%s %s: on %.0f sphere pixels, the cylinders change the reference by %.4f "
                   "(mean), bond_ao changes osao by %.4f, r %.3f\n",
                   s.name.c_str(), m.name.c_str(), n, sr / n, sd / n, osao::pearson(d, ref_delta));
    }
    first = a;
    check_coverage(a, ref.ambient, s.name + " mode " + m.name);
    sc.r = osao::pearson(a, ref.ambient);
    sc.err = osao::mean_abs_error(a, ref.ambient);
    if (std::getenv("AO_SUITE_BIAS")) {  // lead's tuning aid: means and slope of osao on ref
      double n = 0, sa = 0, sr = 0, sar = 0, srr = 0;
      for (size_t i = 0; i < a.size(); ++i)
        if (std::isfinite(a[i]) && std::isfinite(ref.ambient[i]))
          n += 1, sa += a[i], sr += ref.ambient[i], sar += a[i] * ref.ambient[i],
              srr += ref.ambient[i] * ref.ambient[i];
      std::fprintf(stderr, "%s %s: mean ref %.3f osao %.3f slope %.3f\n", s.name.c_str(),
                   m.name.c_str(), sr / n, sa / n,
                   (sar / n - sa / n * sr / n) / (srr / n - sr / n * sr / n));
    }
    if (const char* dir = std::getenv("AO_SUITE_DUMP")) {  // tuning aid: raw factors, W x H f32
      std::string base = s.name;
      std::replace(base.begin(), base.end(), ':', '_');
      auto dump = [&](const std::string& name, const std::vector<float>& v) {
        std::ofstream(std::string(dir) + "/" + base + "." + name + ".f32", std::ios::binary)
            .write(reinterpret_cast<const char*>(v.data()), std::streamsize(v.size() * 4));
      };
      dump(m.name, a);
      dump("ref", ref.ambient);
    }
    row.modes.push_back(sc);
    pictures.push_back(grey(a, cam.width, cam.height));
  }
  if (!s.ssao.empty() && s.ssao_width == cam.width && s.ssao_height == cam.height) {
    check_coverage(s.ssao, ref.ambient, s.name + " dump image");
    row.ssao.r = osao::pearson(s.ssao, ref.ambient);
    row.ssao.err = osao::mean_abs_error(s.ssao, ref.ambient);
    pictures.push_back(grey(s.ssao, cam.width, cam.height));
  }
  if (!o.pictures.empty()) {
    std::string base = s.name;
    std::replace(base.begin(), base.end(), ':', '_');
    osao::write_image(o.pictures + "/" + base + ".png", beside(pictures));
  }
  return row;
}

std::string cell(double v, const char* fmt) {
  if (!std::isfinite(v)) return "-";
  char b[32];
  std::snprintf(b, sizeof b, fmt, v);
  return b;
}

void print_header(const Options& o) {
  std::printf("| scene | particles |");
  for (const Mode& m : o.modes) std::printf(" %s r | %s err |", m.name.c_str(), m.name.c_str());
  std::printf(" ssao r | ssao err |");
  for (const Mode& m : o.modes) std::printf(" %s ms |", m.name.c_str());
  std::printf(" ref s | ref noise r | ref noise err |\n|---|---|");
  for (size_t i = 0; i < 3 * o.modes.size() + 5; ++i) std::printf("---|");
  std::printf("\n");
}

void print_row(const Row& r) {
  std::printf("| %s | %zu |", r.name.c_str(), r.particles);
  for (const Score& s : r.modes)
    std::printf(" %s | %s |", cell(s.r, "%.4f").c_str(), cell(s.err, "%.4f").c_str());
  std::printf(" %s | %s |", cell(r.ssao.r, "%.3f").c_str(), cell(r.ssao.err, "%.4f").c_str());
  for (const Score& s : r.modes) std::printf(" %s |", cell(s.ms, "%.0f").c_str());
  std::printf(" %s | %s | %s |\n", cell(r.ref_s, "%.1f").c_str(), cell(r.noise_r, "%.3f").c_str(),
              cell(r.noise_err, "%.3f").c_str());
  std::fflush(stdout);
}

double median(std::vector<double> v) {
  v.erase(std::remove_if(v.begin(), v.end(), [](double x) { return !std::isfinite(x); }), v.end());
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  return v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
}

double lowest(const std::vector<double>& v, double sign) {  // sign -1: the highest
  double m = NAN;
  for (double x : v)
    if (std::isfinite(x) && !(sign * m <= sign * x)) m = x;
  return m;
}

// Over the scenes, per mode and for ssao: the median r and error, the worst (lowest r, highest
// error), and on how many scenes with LAMMPS pictures a mode's r is above ssao's and its error
// at most ssao's (issue 13's targets).
void print_summary(const std::vector<Row>& rows, const Options& o) {
  auto column = [&](auto get) {
    std::vector<double> v;
    for (const Row& r : rows) v.push_back(get(r));
    return v;
  };
  std::vector<std::vector<double>> r, e;
  for (size_t m = 0; m < o.modes.size(); ++m) {
    r.push_back(column([&](const Row& x) { return x.modes[m].r; }));
    e.push_back(column([&](const Row& x) { return x.modes[m].err; }));
  }
  r.push_back(column([](const Row& x) { return x.ssao.r; }));
  e.push_back(column([](const Row& x) { return x.ssao.err; }));
  std::printf("| **median** | |");
  for (size_t m = 0; m < r.size(); ++m)
    std::printf(" %s | %s |", cell(median(r[m]), "%.3f").c_str(),
                cell(median(e[m]), "%.3f").c_str());
  std::printf("\n| **worst** | |");
  for (size_t m = 0; m < r.size(); ++m)
    std::printf(" %s | %s |", cell(lowest(r[m], 1), "%.3f").c_str(),
                cell(lowest(e[m], -1), "%.3f").c_str());
  std::printf("\n| **vs ssao** (scenes) | |");
  for (size_t m = 0; m + 1 < r.size(); ++m) {
    int above = 0, level = 0, n = 0;
    for (size_t i = 0; i < rows.size(); ++i) {
      if (!std::isfinite(rows[i].ssao.r)) continue;
      ++n;
      above += r[m][i] > rows[i].ssao.r;
      level += e[m][i] <= rows[i].ssao.err;
    }
    std::printf(" r above: %d/%d | err at most: %d/%d |", above, n, level, n);
  }
  std::printf(" | |\n");
}

// The reference against a case with an exact answer: a point on a plane (the top of a huge
// sphere) under a sphere of radius R centred at height h on its normal sees the sky less the
// cosine-weighted part the sphere covers, (R / h)^2. With h = 12, R = 3 the occluder is far
// beyond the 4-unit cut-off of reference_ambient: 1 - 1/16 here, 1 there.
// The self-tests' camera (view 60 30 over a box of 20 about the origin, 33 x 33 pixels) and
// the pixel that shows the origin.
osao::Camera origin_camera() {
  osao::ViewSettings view;
  osao::Box framing;
  framing.lo = {-10, -10, -10}, framing.hi = {10, 10, 10};
  return osao::make_camera(view, framing, 33, 33);
}
size_t origin_pixel(const osao::Camera& cam) {
  const glm::dvec3 d = glm::dvec3(0) - cam.center;
  const int ix = int(std::lround(glm::dot(d, cam.right) / cam.pixel_size)) + cam.width / 2;
  const int iy = int(std::lround(glm::dot(d, cam.up) / cam.pixel_size)) + cam.height / 2;
  return size_t(cam.height - 1 - iy) * cam.width + size_t(ix);
}

bool exact_case() {
  const double R = 3, h = 12, big = 1e4;
  std::vector<osao::Sphere> spheres = {{0, 0, float(-big), float(big), 0},
                                       {0, 0, float(h), float(R), 0}};
  // view 60 30: the sight line to the point passes beside what lies above it
  const osao::Camera cam = origin_camera();
  const size_t p = origin_pixel(cam);
  const double expected = 1 - (R / h) * (R / h);
  const double got = osao::reference_sky(spheres, cam, 4096, 1).ambient[p];
  const double bounded = osao::reference_ambient(spheres, cam, 4096, 4, 1).ambient[p];
  std::printf(
      "self-test: sky visibility under a sphere %.0f away: %.4f (exact %.4f); with the "
      "4-unit cut-off %.4f\n",
      h - R, got, expected, bounded);
  // 4096 stratified rays: the estimate's standard deviation is below 0.004.
  return std::abs(got - expected) < 0.015 && bounded == 1;
}

// The grid walk against brute force: on a random clump of overlapping spheres of two sizes,
// reference_sky must give what reference_ambient gives with a cut-off longer than the clump
// (the same rays, every sphere tested), up to float rounding at grazing rays.
bool walk_matches_brute_force() {
  std::vector<osao::Sphere> spheres;
  uint64_t state = 7;
  auto next = [&] {
    state = state * 6364136223846793005ull + 1442695040888963407ull;
    return double(state >> 11) * 0x1.0p-53;
  };
  for (int i = 0; i < 600; ++i)
    spheres.push_back(
        {float(12 * next()), float(12 * next()), float(12 * next()), float(i % 10 ? 0.5 : 1.5), 0});
  osao::ViewSettings view;
  osao::Box framing;
  framing.hi = {12, 12, 12};
  osao::Camera cam = osao::make_camera(view, framing, 64, 48);
  osao::ReferenceAO sky = osao::reference_sky(spheres, cam, 32, 3);
  osao::ReferenceAO brute = osao::reference_ambient(spheres, cam, 32, 100, 3);
  size_t differ = 0, pixels = 0;
  for (size_t i = 0; i < sky.ambient.size(); ++i) {
    if (std::isfinite(sky.ambient[i]) != std::isfinite(brute.ambient[i])) return false;
    pixels += std::isfinite(sky.ambient[i]);
    differ += std::isfinite(sky.ambient[i]) && sky.ambient[i] != brute.ambient[i];
  }
  std::printf(
      "self-test: grid walk against brute force on %zu pixels: %zu differ, mean |diff| "
      "%.5f\n",
      pixels, differ, osao::mean_abs_error(sky.ambient, brute.ambient));
  return pixels > 500 && osao::mean_abs_error(sky.ambient, brute.ambient) < 0.002;
}

// The cylinders of reference_sky_bonded against an exact case: a point on a plane under a long
// cylinder of radius r parallel to it, its axis at height h above the point, sees the cylinder
// as cosine-weighted fraction r / h of the sky (the 2-D view factor: tangents at +-asin(r / h)).
bool bonded_case() {
  const double r = 1, h = 4, half = 300, big = 1e4;
  std::vector<osao::Sphere> spheres = {{0, 0, float(-big), float(big), 0}};
  osao::BondSet bonds;
  bonds.atoms = {{float(-half), 0, float(h), 0.5f, 0}};
  bonds.halves = {{{float(half), 0, float(h)}, float(r), 0, 0xffffffffu}};
  // view 60 30: the sight line to the point passes beside what lies above it
  const osao::Camera cam = origin_camera();
  const size_t p = origin_pixel(cam);
  osao::ReferenceAO ref = osao::reference_sky_bonded(spheres, bonds, cam, 4096, 1);
  const double expected = 1 - r / h, got = ref.ambient[p];
  // The pixel must see the plane (depth of the origin), not the cylinder.
  const double depth = glm::dot(glm::dvec3(0) - cam.center, -cam.back);
  std::printf(
      "self-test: sky visibility under a cylinder %.0f away: %.4f (exact %.4f), depth %.3f "
      "(plane %.3f)\n",
      h - r, got, expected, ref.depth[p], depth);
  return std::abs(got - expected) < 0.015 && std::abs(ref.depth[p] - depth) < 0.05;
}

int self_test() {
  bool exact = exact_case(), walk = walk_matches_brute_force(), bonded = bonded_case();
  return exact && walk && bonded ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc == 2 && std::string(argv[1]) == "--self-test") return self_test();
  Options o = parse(argc, argv);
  try {
    std::vector<std::string> names = scene_names(o);
    if (names.empty()) usage("no scenes (give --data DIR made by bench/ao_suite.sh)");
    for (const Mode& m : o.modes) {  // a bad mode fails before any reference is computed
      osao::Settings check;
      try {
        osao::apply_settings(m.words, check);
      } catch (const osao::SettingsError& e) {
        throw std::runtime_error("--mode " + m.name + ": " + e.what());
      }
    }
    if (!o.pictures.empty()) fs::create_directories(o.pictures);
    std::printf(
        "reference: %d cosine-weighted rays per pixel, unbounded, no periodic images; "
        "osao box %s\n",
        o.samples, o.nonperiodic ? "marked non-periodic" : "as dumped");
    for (const Mode& m : o.modes) {
      std::printf("mode %s:", m.name.c_str());
      for (const auto& w : m.words) std::printf(" %s", w.c_str());
      std::printf("\n");
    }
    print_header(o);
    std::vector<Row> rows;
    for (const std::string& n : names) {
      Scene s = n.rfind("gen:", 0) == 0   ? load_generated(n.substr(4))
                : n.rfind("mol:", 0) == 0 ? load_molecule(n.substr(4))
                                          : load_real(o.data, n);
      rows.push_back(score_scene(s, o));
      print_row(rows.back());
    }
    print_summary(rows, o);
    if (!o.pictures.empty())
      std::printf("pictures (reference | each mode | ssao) in %s\n", o.pictures.c_str());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "ao_suite: %s\n", e.what());
    return 1;
  }
  return 0;
}
