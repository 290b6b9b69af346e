// osao-render: renders particle files (LAMMPS text dumps, XYZ, GROMACS, PDB, DCD) offline, one
// image per frame, with the same keywords as an input deck.
#include <signal.h>
#include <stdio_ext.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdarg>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <memory>
#include <stdexcept>
#include <string>
#include <unordered_map>
#include <vector>

#include "config/deck.h"
#include "config/memory_budget.h"
#include "config/settings.h"
#include "frame/annotations.h"
#include "frame/pipeline.h"
#include "osao/osao_process.h"
#include "palette.h"
#include "particle_file.h"
#include "stream/image_stream.h"
#include "supersample.h"
#include "threads.h"
#include "tools/gzip_input.h"
#include "tools/lammps_data.h"

namespace {

// Ctrl-C (or a TERM): the frame being drawn is finished and written, then the stream is closed
// as at the end (manifest, no lock, no half-written file left) and the process ends by the
// signal. A second one stops at once. Signals within half a second of the first are the same
// one: `timeout`, srun and mpirun pass it to the child and to its process group (as osao-imd).
// Lock-free atomics, write(), clock_gettime() and _exit() are safe in a handler, which any
// thread may run.
std::atomic<int> interrupted{0};
std::atomic<long> interrupted_at{0};  // tenths of a second
static_assert(std::atomic<int>::is_always_lock_free && std::atomic<long>::is_always_lock_free);

extern "C" void on_interrupt(int signal) {
  const int saved_errno = errno;
  timespec now{};
  clock_gettime(CLOCK_MONOTONIC, &now);
  const long tenths = long(now.tv_sec % 100000000) * 10 + now.tv_nsec / 100000000;
  if (interrupted.load() == 0) {
    interrupted_at.store(tenths);
    interrupted.store(signal);
    const char message[] =
        "\nosao-render: interrupted: finishing the frame being drawn, then stopping (again to "
        "stop at once)\n";
    [[maybe_unused]] const ssize_t n = write(STDERR_FILENO, message, sizeof message - 1);
  } else if (tenths - interrupted_at.load() > 5) {
    _exit(128 + signal);
  }
  errno = saved_errno;
}

void catch_interrupts() {
  osao::GzipBuf::stop_waiting_when(&interrupted);  // a pipe waited on ends at the signal
  // A closed terminal or ssh connection (SIGHUP) too; under nohup it stays ignored.
  for (int s : {SIGINT, SIGTERM, SIGHUP}) {
    struct sigaction old {};
    sigaction(s, nullptr, &old);
    if (old.sa_handler == SIG_IGN) continue;  // a background job's: it stays ignored
    struct sigaction a {};
    a.sa_handler = on_interrupt;
    a.sa_flags = SA_RESTART;  // a read from a pipe goes on, not an error (EINTR)
    sigemptyset(&a.sa_mask);
    sigaction(s, &a, nullptr);
  }
}

const char* const kUsage =
    "usage: osao-render FILE... [--topology FILE] [--atom-style STYLE] [keyword value...]\n"
    "  Renders every frame of LAMMPS dumps (dump atom / dump custom, text or binary), XYZ files\n"
    "  (extended XYZ too), LAMMPS data files (write_data, with their bonds), GROMACS .gro, .xtc\n"
    "  and .trr, PDB and DCD files, each found by its content, gzip'ed or not. FILE '-' is\n"
    "  standard input (its frames: stdin.*.png). A named pipe is read once too, its frames named\n"
    "  after it; the shell's <(...), a descriptor's name (/dev/fd/N), gives stdin.*.png as '-'.\n"
    "  GROMACS lengths are read in Angstrom (nm x 10).\n"
    "  --topology FILE       types (elements) for .xtc, .trr and .dcd frames, from a .gro, .pdb\n"
    "                        or LAMMPS data file of the same atoms; a data file's bonds for\n"
    "                        those and for dumps (matched by their id column; `bond atom D`)\n"
    "  --atom-style STYLE    a LAMMPS data file's atom style where its Atoms line names none\n"
    "                        (the run's atom_style: atomic, charge, bond, angle, molecular,\n"
    "                        full, sphere)\n"
    "  Keywords (as in an osao deck; see docs/deck.md):\n"
    "    deck FILE             first: a deck file's keywords (those after it override them)\n"
    "    every N               only the steps that are multiples of N (default: every frame)\n"
    "    output PATTERN        image files, '*' becomes the step (default: FILE.*.png in the\n"
    "                          working directory, FILE's name without its last extension;\n"
    "                          stdin.*.png for '-' and <(...))\n"
    "    size W H              image size in pixels (default 512 512)\n"
    "    view THETA PHI        camera direction in degrees, as dump image (default 60 30)\n"
    "    zoom Z | up X Y Z | center s|d CX CY CZ | projection ortho|persp [FOV]\n"
    "    camera X Y Z look_at X Y Z up X Y Z fov DEG|ortho WIDTH\n"
    "    color TYPE COLOR | radius TYPE R | diameter TYPE D | background COLOR\n"
    "    opacity TYPE A        0 (not drawn) to 1 (opaque): see-through types\n"
    "    bond atom|type WIDTH  bonds (data file, --topology) | fsaa yes | samples N\n"
    "    label \"TEXT {step}\" | legend yes | scalebar LENGTH UNIT\n"
    "    box yes|no [DIAM] | boxcolor COLOR | depth yes|no (Z channel in .exr)\n"
    "    ao vertex_cones|fragment_cones|fragment|vertex|off | strength S | offset VOXELS\n"
    "    volume auto|NX NY NZ | slice PX PY PZ NX NY NZ [width W] | color_by ... auto\n"
    "    volume_gen cpu|gpu | shade lit|color|ao | ao_channel yes|no (AO channel in .exr)\n"
    "    views NAME THETA PHI ... | views orbit K   several cameras, one file each\n"
    "    movie FILE fps N [view NAME]   also encode the frames with ffmpeg (output none: only)\n"
    "    color_by COLUMN MAP MIN MAX     colour by a dump column (c_pe, vx, ...): viridis,\n"
    "                          plasma, coolwarm or grey from MIN to MAX\n"
    "    compression N         PNG deflate level, 0 (fastest) to 12 (smallest) (default 1)\n"
    "    log screen|none|FILE  where each frame's line and the summary go (default screen; host:\n"
    "                          none, osao-render has no host to take them)\n";

// A file that can be read once only: standard input ("-") or a named pipe (`mkfifo`, the shell's
// `<(...)`), which is told by its first bytes as it is read, never opened twice.
bool read_once(const std::string& path) {
  std::error_code ec;
  return path == "-" || std::filesystem::is_fifo(path, ec);
}

// --atom-style STYLE: a LAMMPS data file's atom style where its Atoms line names none (LAMMPS
// takes it from the run's atom_style). Every reader of this program's files reads it.
std::string atom_style;

// The input files (the leading arguments that name files) and the keywords after them; an exit
// status when the arguments are all there is to it (help, usage), else -1.
int read_arguments(int argc, char** argv, std::vector<std::string>& files,
                   std::vector<std::string>& tokens, std::string& topology) {
  for (int i = 1; i < argc; ++i) {
    std::string a = argv[i];
    if (a == "-h" || a == "--help") {
      std::fputs(kUsage, stdout);
      return 0;
    }
    if (a == "--topology") {
      if (i + 1 == argc) {
        std::fputs("osao-render: --topology needs a file (.gro, .pdb, LAMMPS data)\n", stderr);
        return 2;
      }
      topology = argv[++i];
      continue;
    }
    if (a == "--atom-style") {
      if (i + 1 == argc) {
        std::fprintf(stderr, "osao-render: --atom-style needs a style (%s)\n",
                     osao::data_atom_styles());
        return 2;
      }
      atom_style = argv[++i];
      if (!osao::is_data_atom_style(atom_style)) {
        std::fprintf(stderr, "osao-render: --atom-style '%s': osao reads %s\n", atom_style.c_str(),
                     osao::data_atom_styles());
        return 2;
      }
      continue;
    }
    std::error_code ec;  // a name too long for the system is no file, not an exception
    const bool is_file = read_once(a) || std::filesystem::is_regular_file(a, ec);
    if (a.rfind("--", 0) == 0 && !is_file) {
      const std::string hint = osao::nearest_word(a, {"--help", "--topology", "--atom-style"});
      std::fprintf(stderr, "osao-render: unknown option %s%s (see osao-render --help)\n", a.c_str(),
                   hint.empty() ? "" : ("; did you mean " + hint + "?").c_str());
      return 2;
    }
    if (tokens.empty() && !osao::is_setting_keyword(a) && is_file)
      files.push_back(a);
    else
      tokens.push_back(a);
  }
  if (!files.empty()) return -1;
  if (!tokens.empty() && tokens[0] == "deck") {
    std::fputs(
        "osao-render: give the files first: osao-render FILE... deck FILE [keyword value...]\n",
        stderr);
    return 2;
  }
  if (!tokens.empty() && !osao::is_setting_keyword(tokens[0])) {
    struct stat st {};  // a name too long to look up is said as not readable
    const bool there =
        ::lstat(tokens[0].c_str(), &st) == 0 || (errno != ENOENT && errno != ENOTDIR);
    std::fprintf(stderr,
                 there ? "osao-render: '%s' is not a readable file (a regular file, a named pipe, "
                         "or '-' for standard input)\n"
                       : "osao-render: '%s' does not exist (give a particle file, a named pipe, "
                         "or '-' for standard input)\n",
                 tokens[0].c_str());
    return 2;
  }
  std::fputs(kUsage, stderr);
  return 2;
}

// A name that is a descriptor's, not the file's: the shell's process substitution `<(...)`
// (bash's /dev/fd/63, zsh's /proc/self/fd/12), /dev/fd/N or /proc/PID/fd/N of any descriptor,
// /dev/stdin. Its number says nothing of what is read.
bool descriptor_path(const std::string& file) {
  const std::filesystem::path p = std::filesystem::path(file).lexically_normal();
  if (p == "/dev/stdin") return true;
  const std::string number = p.filename().string();
  if (number.empty() ||
      !std::all_of(number.begin(), number.end(), [](char c) { return c >= '0' && c <= '9'; }))
    return false;
  const std::filesystem::path dir = p.parent_path();
  return dir == "/dev/fd" || (dir.filename() == "fd" && dir.parent_path().parent_path() == "/proc");
}

// The name of a file's frames without `output`: the file's own without its extension; standard
// input's are stdin.*.png ("-" would make names that read as options), and so are those of a
// descriptor's name (`<(...)`: /dev/fd/63 made 63.*.png); a '*' in the name would be a second
// step.
std::string stream_stem(const std::string& file) {
  std::string stem =
      file == "-" || descriptor_path(file) ? "stdin" : std::filesystem::path(file).stem().string();
  std::replace(stem.begin(), stem.end(), '*', '_');
  return stem;
}

// Without `output`, each file's frames go to FILE.*.png in the current directory: two files of
// one name (a/run.dump, b/run.dump) would write the same frames and manifest. Refused before
// anything is rendered; with `output` all files are one stream, a step seen twice replacing
// its frame.
void check_streams(const std::vector<std::string>& files, const osao::Settings& settings) {
  if (std::count(files.begin(), files.end(), "-") > 1)
    throw osao::SettingsError("'-' (standard input) is given twice; it can be read once");
  if (!osao::output_pattern(settings).empty() || !settings.write_images) return;
  for (size_t i = 0; i < files.size(); ++i) {
    // The frames are named after the file, and the manifest names them in UTF-8 (`output`).
    if (osao::first_non_utf8(stream_stem(files[i])) != std::string::npos)
      throw osao::SettingsError("'" + files[i] +
                                "': its frames would be named after it, and its name is not "
                                "UTF-8, which the manifest and the viewer page need; give "
                                "`output PATTERN` with a UTF-8 name");
    for (size_t j = 0; j < i; ++j) {
      const auto a = stream_stem(files[j]), b = stream_stem(files[i]);
      if (a == b && std::filesystem::path(files[j]) != std::filesystem::path(files[i]))
        throw osao::SettingsError("'" + files[j] + "' and '" + files[i] + "' would both write " +
                                  a + ".*.png and its manifest; give `output PATTERN` " +
                                  "(one stream for all the files, in their order) or render them " +
                                  "one at a time");
    }
  }
}

// The types of a trajectory's atoms (.xtc, .trr, .dcd have none): the first frame of a .gro,
// .pdb or LAMMPS data file of the same atoms.
osao::ParticleFrame read_topology(const std::string& path) {
  osao::ParticleFileReader reader(path, "", atom_style);
  osao::ParticleFrame frame;
  reader.next(frame);
  if (!osao::has_types(reader.format()))
    throw osao::ParseError(path +
                           ": a trajectory, not a topology (use a .gro, .pdb or LAMMPS "
                           "data file of the same atoms)");
  for (const std::string& note : frame.notes)
    std::fprintf(stderr, "osao-render: %s: %s\n", path.c_str(), note.c_str());
  frame.notes.clear();
  return frame;
}

// The element names of the topology, or of the first file where it names them (.gro, .pdb), as
// `element` words; none if one of them is no element. Put before the user's keywords, so that
// their `color` and `radius` win.
std::vector<std::string> element_words(const std::vector<std::string>& names) {
  if (names.empty()) return {};
  std::vector<std::string> words = {"element"};
  for (const auto& name : names) {
    if (!osao::element_style(name)) return {};
    words.push_back(name);
  }
  return words;
}

// Where not every name is an element (a TIP4P water's virtual site MW, a dummy atom), each
// that is one is drawn in its element's colour and size where no `color` or `radius` of the
// user's says otherwise, as XYZ's names are (Replay::name_types). One such name left every
// type plain.
void elements_where_unset(const std::vector<std::string>& names, osao::Settings& s) {
  for (size_t k = 0; k < names.size(); ++k)
    if (const auto e = osao::element_style(names[k]))
      osao::set_type_look_where_unset(s.appearance, int(k + 1), e->color, float(0.5 * e->diameter));
}

// The names of the types of a first frame, where they are to be said and drawn as elements: a
// .gro's or .pdb's elements. XYZ's names are not: any frame of any file may name a new one, so
// the replay draws each as it comes (Replay::name_types).
std::vector<std::string> named_types(osao::ParticleFormat format, const osao::ParticleFrame& f) {
  using F = osao::ParticleFormat;
  return format == F::gro || format == F::pdb ? f.type_names : std::vector<std::string>{};
}

// A 2-D run's frame: every particle in one plane z = c (LAMMPS keeps a 2-D run's atoms at
// z = 0, whatever thickness its dumped box has).
bool planar(const osao::ParticleFrame& f) {
  if (f.count() < 2) return false;
  for (size_t i = 1; i < f.count(); ++i)
    if (f.position[3 * i + 2] != f.position[2]) return false;
  return true;
}

// Whether a first frame is drawn as fix osao draws a 2-D run (from above, z collapsed to the
// plane): LAMMPS's files (a dump, text or binary, a data file, or XYZ, which `dump xyz` writes),
// planar, in a box a 2-D run can have (no xz or yz tilt). GROMACS, PDB and DCD files come from
// 3-D codes (a molecule's atoms may share a z by chance).
bool drawn_as_2d(osao::ParticleFormat format, const osao::ParticleFrame& f) {
  using F = osao::ParticleFormat;
  const bool lammps = format == F::lammps_dump || format == F::lammps_binary_dump ||
                      format == F::lammps_data || format == F::xyz;
  return lammps && planar(f) && std::isfinite(f.position[2]) && f.box.tilt[1] == 0 &&
         f.box.tilt[2] == 0;
}

// Files whose types may be names, numbered in the order first seen, file after file: XYZ's, and
// a text dump's element column (dump_modify element) where it has no type column.
bool named_by_text(osao::ParticleFormat format) {
  return format == osao::ParticleFormat::xyz || format == osao::ParticleFormat::lammps_dump;
}

// Renders every frame of every file through one image stream (a manifest and a viewer page
// next to the frames, as a live run leaves them), one progress line per picture.
class Replay {
 public:
  Replay(const osao::Settings& settings, const osao::ParticleFrame* topology,
         const std::string& topology_path, bool layers, std::vector<std::string> inputs)
      : layers_(layers),
        settings_(settings),
        pipeline_(settings),
        cameras_(osao::frame_views(settings)),
        topology_(topology),
        topology_path_(topology_path),
        inputs_(std::move(inputs)) {
    pipeline_.leave_room_for(&annotations_);
    const auto& context = pipeline_.renderer().context();
    std::fprintf(stderr, "osao-render: OpenGL renderer %s (%s)\n", context.renderer().c_str(),
                 context.platform().c_str());
    for (size_t k = 0; k < cameras_.size(); ++k)
      if (cameras_[k].name == settings.movie_view) movie_view_ = k;
  }

  // `opened`, `first`: the file's reader and first frame where main read it already.
  void file(const std::string& file, std::unique_ptr<osao::ParticleFileReader> opened = nullptr,
            osao::ParticleFrame* first = nullptr) {
    // The first frame is read before the stream opens: a file that is refused leaves no
    // manifest, page or lock behind.
    std::unique_ptr<osao::ParticleFileReader> owned =
        opened ? std::move(opened)
               : std::make_unique<osao::ParticleFileReader>(file, settings_.color_by, atom_style);
    osao::ParticleFileReader& reader = *owned;
    // XYZ names keep their types file to file.
    if (!first && named_by_text(reader.format())) reader.continue_names(xyz_names_);
    osao::ParticleFrame frame;
    if (first)
      frame = std::move(*first);
    else if (!reader.next(frame))
      return;
    const bool typed = osao::has_types(reader.format());
    if (!typed && !topology_)
      std::fprintf(stderr,
                   "osao-render: %s names no atom types: all are type 1 (--topology FILE gives "
                   "them from a .gro, .pdb or LAMMPS data file)\n",
                   file.c_str());
    if (!typed) type_by_topology(file, frame);
    bonds_by_topology(file, frame, typed, reader.format());
    std::string pattern = osao::output_pattern(settings_);
    if (pattern.empty()) pattern = stream_stem(file) + ".*.png";
    const bool opens = !stream_ || (settings_.write_images && pattern != pattern_);
    if (!stream_) {
      // `log`: the progress lines and the summary on stdout (screen), in a file, or none; a
      // file that cannot be the log is refused before the stream opens.
      FILE* log = osao::open_log_file(settings_.log, pattern, settings_.movie, inputs_);
      log_.reset(log != stdout && log != stderr ? log : nullptr);
      log_to_ = log;
      stream_ = std::make_unique<osao::ImageStream>(osao::stream_settings(settings_), pattern);
    } else if (opens)
      stream_->open_images(pattern);
    if (opens && !stream_->earlier_note().empty())
      std::fprintf(stderr, "osao-render: %s\n", stream_->earlier_note().c_str());
    pattern_ = pattern;
    do {
      name_types(reader.format(), frame);
      step(file, frame);
    } while (!interrupted.load() && reader.next(frame) &&
             (typed || type_by_topology(file, frame)) &&
             bonds_by_topology(file, frame, typed, reader.format()));
  }

  // After an error that stops the replay (most often a dump whose last frame is cut short, as
  // a crashed or still running job leaves it): the movie of the frames drawn before it is
  // finished and put in place, not dropped with the stream. What to say of it; "" without one.
  std::string keep_movie() {
    if (!stream_ || !stream_->has_movie()) return "";
    try {
      const std::string why = stream_->finish();
      if (!why.empty()) return why;
    } catch (const std::exception& e) {
      return e.what();
    }
    const long long n = stream_->movie_frames();
    if (n == 0) return "";  // none drawn, or the movie had stopped already (said then)
    return "the movie " + settings_.movie + " holds the " + std::to_string(n) +
           (n == 1 ? " frame" : " frames") + " drawn before the error";
  }

  void finish() {
    const std::string why = stream_ ? stream_->finish() : "";
    if (!why.empty()) throw std::runtime_error(why);
    // The summary, as a live run's (run.cpp): what was drawn of what was read, and the time.
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - started_).count();
    say("%lld frame%s drawn of %lld read; %.2f s\n", (long long)drawn_, drawn_ == 1 ? "" : "s",
        (long long)frames_, seconds);
    if (!drawn_ && frames_ > 0 && settings_.every > 1 && !interrupted.load())
      std::fprintf(stderr,
                   "osao-render: no frame drawn: none of the %lld frames read has a step that is "
                   "a multiple of %lld (every)\n",
                   (long long)frames_, (long long)settings_.every);
  }

 private:
  bool type_by_topology(const std::string& file, osao::ParticleFrame& frame) const {
    if (!topology_) return true;
    if (topology_->count() != frame.count())
      throw osao::ParseError(file + ": step " + std::to_string(frame.step) + " has " +
                             std::to_string(frame.count()) + " atoms, the topology " +
                             topology_path_ + " " + std::to_string(topology_->count()));
    frame.type = topology_->type;
    frame.radius = topology_->radius;
    frame.type_names = topology_->type_names;
    return true;
  }

  // XYZ's names that are new in this frame (ASE's Cu, O; the reader numbers them in the order
  // first seen, file after file): each that is an element is drawn in its colour and size from
  // here on, where no `color` or `radius` says otherwise, and said; the others (labels: C1 ...
  // CN) stay plain types. It was all of the first frame's names or none, and never a later one.
  void name_types(osao::ParticleFormat format, const osao::ParticleFrame& frame) {
    if (!named_by_text(format) || frame.type_names.size() <= xyz_names_.size()) return;
    for (size_t k = xyz_names_.size(); k < frame.type_names.size(); ++k) {
      const std::string& name = frame.type_names[k];
      const auto e = osao::element_style(name);
      if (!e) continue;
      pipeline_.set_type_look_where_unset(int(k + 1), e->color, float(0.5 * e->diameter));
      std::fprintf(stderr, "osao-render: type %zu is %s (drawn in its element's colour and size)\n",
                   k + 1, name.c_str());
    }
    xyz_names_ = frame.type_names;
  }

  // The topology's bonds (a LAMMPS data file's) on a frame that has none of its own: a
  // trajectory holds the topology's atoms in its order (.xtc, .trr, .dcd); a dump is matched by
  // its atoms' IDs (its id column), so it may hold them in any order, or a group of them.
  bool bonds_by_topology(const std::string& file, osao::ParticleFrame& frame, bool typed,
                         osao::ParticleFormat format) {
    if (!frame.bonds.empty()) return true;
    if (!topology_ || topology_->bonds.empty()) {
      if (settings_.appearance.bonds.draw && !no_bonds_said_)
        std::fprintf(stderr,
                     "osao-render: %s has no bonds%s and no --topology gives them: `bond` draws "
                     "none (a LAMMPS data file and a PDB file's CONECT records hold them: render "
                     "it, or give it as --topology for a trajectory or dump of the same atoms)\n",
                     file == "-" ? "standard input" : file.c_str(),
                     format == osao::ParticleFormat::pdb ? " (no CONECT records)" : "");
      no_bonds_said_ = true;
      return true;
    }
    if (!typed) {
      frame.bonds = topology_->bonds, frame.bond_type = topology_->bond_type;
      return true;
    }
    if (frame.id.size() != frame.count()) {
      if (!no_ids_said_)
        std::fprintf(stderr,
                     "osao-render: %s has no id column: the bonds of %s cannot be placed on its "
                     "atoms and are not drawn (write the dump with id among its columns)\n",
                     file.c_str(), topology_path_.c_str());
      no_ids_said_ = true;
      return true;
    }
    index_of_id_.clear();
    index_of_id_.reserve(frame.count());
    for (size_t i = 0; i < frame.count(); ++i) index_of_id_[frame.id[i]] = int32_t(i);
    const std::vector<int32_t>& pairs = topology_->bonds;
    // A .gro's or PDB's atoms have no IDs: theirs are 1, 2, ... in the file's order (as LAMMPS
    // numbers atoms read from one).
    const auto id_of = [&](int32_t i) {
      return topology_->id.size() == topology_->count() ? topology_->id[size_t(i)] : int64_t(i) + 1;
    };
    for (size_t k = 0; k + 1 < pairs.size(); k += 2) {
      auto a = index_of_id_.find(id_of(pairs[k]));
      auto b = index_of_id_.find(id_of(pairs[k + 1]));
      if (a == index_of_id_.end() || b == index_of_id_.end()) continue;  // not in this dump
      frame.bonds.push_back(a->second), frame.bonds.push_back(b->second);
      frame.bond_type.push_back(topology_->bond_type[k / 2]);
    }
    return true;
  }

  void step(const std::string& file, const osao::ParticleFrame& frame) {
    for (const std::string& note : frame.notes)  // the reader's, each once
      std::fprintf(stderr, "osao-render: %s step %lld: %s\n",
                   file == "-" ? "standard input" : file.c_str(), (long long)frame.step,
                   note.c_str());
    ++frames_;
    if (frame.step % settings_.every != 0) return;  // `every N`: the steps that are multiples
    ++drawn_;
    osao::Box box = frame.box;
    const bool flat = layers_ && planar(frame);  // one pass over the z's a frame
    if (layers_ && !flat && !left_plane_said_) {
      std::fprintf(stderr,
                   "osao-render: %s step %lld: the particles leave their plane: drawn in 3-D from "
                   "here on (the view stays)\n",
                   file == "-" ? "standard input" : file.c_str(), (long long)frame.step);
      left_plane_said_ = true;
    }
    if (flat && frame.has_box) {
      // As fix osao hands a 2-D run over: the box's z, which means nothing, collapsed to the
      // plane and not periodic, so that the density volume is a layer (the cones' flat case).
      box.lo[2] = box.hi[2] = frame.position[2];
      box.periodic[2] = false;
    }
    const char* from = file == "-" ? "standard input" : file.c_str();
    // A cell tilted past thousands of edges, as a live run's (api.cpp's box_of): refused; past
    // a few it is said once with the left-out particles.
    if (const std::string why = frame.has_box ? osao::tilt_refused(box) : ""; !why.empty()) {
      std::fprintf(stderr, "osao-render: %s step %lld: %s; the frame is not drawn\n", from,
                   (long long)frame.step, why.c_str());
      --drawn_;
      return;
    }
    pipeline_.prepare(osao::particle_view(frame), frame.has_box ? &box : nullptr);
    osao::FrameFacts facts;
    facts.step = frame.step;
    facts.time = frame.time;  // NaN where the file does not say
    facts.particles = pipeline_.counts().drawn;
    facts.counts = pipeline_.counts();
    const std::string left_out = left_out_.message(facts.counts, settings_.appearance.colormap,
                                                   frame.has_box ? &box : nullptr);
    if (!left_out.empty())
      std::fprintf(stderr, "osao-render: %s step %lld: %s\n", from, (long long)frame.step,
                   left_out.c_str());
    if (!pipeline_.scalar_range_found().empty())
      say("step %lld: %s\n", (long long)frame.step, pipeline_.scalar_range_found().c_str());
    const auto& t = pipeline_.times();
    facts.volume_ms = t.volume();
    for (size_t k = 0; k < cameras_.size(); ++k, facts.volume_ms = 0) {
      // The pipeline's picture, reused view to view: averaged down in place when supersampled.
      osao::FrameImage& image = const_cast<osao::FrameImage&>(pipeline_.draw(cameras_[k].view));
      if (pipeline_.transparent()) {
        pipeline_.transparent_sums(cameras_[k].view, image.depth, transparent_sums_);
        osao::blend_transparent(transparent_sums_, image);
      }
      osao::resolve_samples(image, osao::sample_factor(settings_));
      annotations_.draw(image, frame.step, facts.time, pipeline_.appearance(),
                        pipeline_.pixel_size());
      for (const std::string& note : annotations_.take_notes())
        std::fprintf(stderr, "osao-render: step %lld: %s\n", (long long)frame.step, note.c_str());
      facts.view = cameras_[k].name;
      facts.draw_ms = t.gpu.total();
      facts.parts = t.parts(facts.volume_ms > 0);
      const osao::Written w = stream_->add(image, facts, k == movie_view_);
      if (!w.warning.empty()) std::fprintf(stderr, "osao-render: %s\n", w.warning.c_str());
      if (!settings_.write_images) continue;
      // As a live run's line (run.cpp) and the manifest have them: the particles drawn (those
      // skipped are said above), the volume as all of prepare, on a frame's first view.
      char bonds[32] = "";
      if (facts.counts.halves)
        std::snprintf(bonds, sizeof bonds, "%zu bonds, ", facts.counts.halves / 2);
      say("step %lld: %zu particles, %sms volume %.1f draw %.1f write %.1f -> %s\n",
          (long long)frame.step, facts.particles, bonds, facts.volume_ms, facts.draw_ms, w.write_ms,
          w.file.c_str());
    }
  }

  // A progress line (or the summary) in the log. One that cannot be written is said once on
  // stderr, and the frames go on without it.
  [[gnu::format(printf, 2, 3)]] void say(const char* format, ...) {
    if (!log_to_) return;
    va_list args;
    va_start(args, format);
    const bool written = std::vfprintf(log_to_, format, args) >= 0 && std::fflush(log_to_) == 0;
    va_end(args);
    if (written) return;
    const int error = errno;
    // A pipe whose reader has gone takes nothing more: its buffered bytes are dropped (the
    // exit's flush would fail again) and no line is written to it.
    if (error == EPIPE && !log_) __fpurge(log_to_), log_to_ = nullptr;
    if (!log_failed_) {
      log_failed_ = true;
      std::fprintf(stderr,
                   "osao-render: cannot write the log %s: %s; the frames go on without it\n",
                   settings_.log.c_str(), std::strerror(error));
    }
  }

  struct CloseFile {
    void operator()(FILE* f) const { std::fclose(f); }
  };
  std::unique_ptr<FILE, CloseFile> log_;  // a log file of our own
  FILE* log_to_ = stdout;                 // where the lines go; null for `log none`
  bool log_failed_ = false;
  const bool layers_;  // the first frame was planar: planar frames are drawn as 2-D runs
  const osao::Settings& settings_;
  osao::FramePipeline pipeline_;
  osao::Annotations annotations_{settings_};
  osao::TransparentSums transparent_sums_;  // a view's, reused
  const std::vector<osao::NamedView> cameras_;
  size_t movie_view_ = 0;
  const osao::ParticleFrame* topology_;
  const std::string topology_path_;
  const std::vector<std::string> inputs_;             // the files read: never the log
  std::unordered_map<int64_t, int32_t> index_of_id_;  // bonds_by_topology's, reused
  std::vector<std::string> xyz_names_;                // XYZ's names so far, in type order
  bool no_ids_said_ = false;
  std::unique_ptr<osao::ImageStream> stream_;
  std::string pattern_;
  osao::LeftOut left_out_;      // each frame's left-out particles, some said once
  bool no_bonds_said_ = false;  // `bond` asked for, and the files give none
  bool left_plane_said_ = false;
  int64_t frames_ = 0, drawn_ = 0;  // read, and drawn (`every`)
  const std::chrono::steady_clock::time_point started_ = std::chrono::steady_clock::now();
};

}  // namespace

int main(int argc, char** argv) {
  osao_restart_with_huge_pages(argv);  // osao/osao_process.h says why
  // A reader of the progress lines that has gone (`osao-render ... | head`) is EPIPE, not the
  // end: the frames, the movie and the manifest go on without the log.
  std::signal(SIGPIPE, SIG_IGN);
  std::vector<std::string> files, tokens;
  std::string topology_path;
  const int done = read_arguments(argc, argv, files, tokens, topology_path);
  if (done >= 0) return done;
  osao::Settings settings;
  int stopped_by = 0;      // the signal that stopped the replay
  std::string movie_kept;  // what an error left of the movie, said after the error
  const auto stop = [&](const char* why, int status) {
    std::fprintf(stderr, "osao-render: %s\n", why);
    if (!movie_kept.empty()) std::fprintf(stderr, "osao-render: %s\n", movie_kept.c_str());
    return status;
  };
  try {
    osao::ParticleFrame topology;
    if (!topology_path.empty()) topology = read_topology(topology_path);
    const auto* top = topology_path.empty() ? nullptr : &topology;
    // The user's settings: `deck FILE`'s lines, then the command line's (which override them),
    // after ours (elements, a 2-D run's view).
    std::vector<osao::Token> user;
    // What is read, which the log must not be (it would append to them).
    std::vector<std::string> inputs;
    for (const std::string& f : files)
      if (f != "-") inputs.push_back(f);
    if (!topology_path.empty()) inputs.push_back(topology_path);
    if (!tokens.empty() && tokens[0] == "deck") {
      if (tokens.size() < 2) throw osao::SettingsError("keyword 'deck' needs a file: deck FILE");
      inputs.push_back(tokens[1]);
      user = osao::read_deck_settings(tokens[1].c_str(), nullptr);
      tokens.erase(tokens.begin(), tokens.begin() + 2);
    }
    for (auto& w : tokens) user.push_back({w, ""});
    auto settings_after = [&](const std::vector<std::string>& ours) {
      std::vector<osao::Token> all;
      for (auto& w : ours) all.push_back({w, ""});
      all.insert(all.end(), user.begin(), user.end());
      osao::Settings s;
      s.every = 1;  // every frame of the files, unless `every N` picks the multiples of N
      osao::apply_settings(all, s);
      return s;
    };
    settings = settings_after({});  // `color_by`, for the first file's reader
    // The first file's first frame, read once here (a pipe is not read ahead): its types' names
    // and whether it is a 2-D run's; the replay draws it.
    std::unique_ptr<osao::ParticleFileReader> first;
    osao::ParticleFrame first_frame;
    bool have_first = false;
    if (!files.empty() && !read_once(files[0])) {
      first = std::make_unique<osao::ParticleFileReader>(files[0], settings.color_by, atom_style);
      have_first = first->next(first_frame);
    }
    const std::vector<std::string> names = top          ? top->type_names
                                           : have_first ? named_types(first->format(), first_frame)
                                                        : std::vector<std::string>{};
    std::vector<std::string> words = element_words(names);
    for (size_t t = 0; t < names.size(); ++t)
      std::fprintf(
          stderr, "osao-render: type %zu is %s%s\n", t + 1, names[t].c_str(),
          osao::element_style(names[t]) ? " (drawn in its element's colour and size)" : "");
    bool layers = have_first && drawn_as_2d(first->format(), first_frame);
    if (layers) {
      // fix osao's defaults for a 2-D run (fix_deck.cpp), before the user's words; a view or
      // camera of the user's turns the rule off.
      std::vector<std::string> with = words;
      for (const char* w : {"view", "0", "0", "up", "0", "1", "0", "zoom", "box"})
        with.push_back(w);
      settings = settings_after(with);
      layers = settings.view.theta == 0 && settings.view.phi == 0 && !settings.view.explicit_camera;
      if (layers)
        std::fprintf(stderr,
                     "osao-render: %s: every particle lies in one plane (z = %g): drawn as a 2-D "
                     "run, from above (view 0 0 up 0 1 0 zoom box; `view` draws it in 3-D)\n",
                     files[0].c_str(), first_frame.position[2]);
    }
    if (!layers) settings = settings_after(words);
    if (words.empty()) elements_where_unset(names, settings);
    check_streams(files, settings);
    // Each picture is written before the next is drawn: one in flight.
    const std::string too_much = osao::memory_problem(settings, 1, -1);
    if (!too_much.empty()) throw osao::SettingsError(too_much);
    Replay replay(settings, top, topology_path, layers, inputs);
    const std::string fewer = osao::ready_thread_pool();  // as a live run: threads.h says why
    if (!fewer.empty()) std::fprintf(stderr, "osao-render: %s\n", fewer.c_str());
    catch_interrupts();
    try {
      for (size_t k = 0; k < files.size() && !interrupted.load(); ++k)
        replay.file(files[k], k == 0 ? std::move(first) : nullptr,
                    k == 0 && have_first ? &first_frame : nullptr);
    } catch (const osao::ParseError&) {
      // The signal ended the wait for a pipe in the middle of a frame: that part of a frame is
      // no error, and no frame.
      if (!interrupted.load()) {
        movie_kept = replay.keep_movie();
        throw;
      }
    } catch (...) {
      movie_kept = replay.keep_movie();
      throw;
    }
    replay.finish();
    stopped_by = interrupted.load();  // said below, once the stream has let go of its lock
  } catch (const osao::DeckError& e) {
    return stop(e.what(), 2);
  } catch (const osao::SettingsError& e) {
    return stop(e.what(), 2);
  } catch (const std::exception& e) {
    return stop(e.what(), 1);
  } catch (...) {
    return stop("internal error (an unknown exception); please report it", 1);
  }
  if (stopped_by) {
    std::fprintf(stderr, "osao-render: stopped by signal %d; the frames written are whole\n",
                 stopped_by);
    // Ended by the signal itself, as a shell expects of a child it interrupted (a loop over
    // files stops at the first Ctrl-C); $? is 128 + the signal either way.
    std::signal(stopped_by, SIG_DFL);
    std::raise(stopped_by);
    return 128 + stopped_by;
  }
  return 0;
}
