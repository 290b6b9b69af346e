// Every file a frame leaves behind: the image (written atomically), its line in the manifest,
// the viewer page next to them, the movie, and the probe that finds out when a blocked output
// directory takes frames again. Rank 0 only; knows nothing of the run that feeds it. The C API
// (through adaptor/run.h) and osao-render both write through it.
#pragma once

#include <cstdint>
#include <cstdio>
#include <memory>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "frame.h"
#include "image_io.h"
#include "manifest_name.h"
#include "output_dir.h"
#include "particles.h"

namespace osao {

class Movie;

// What the stream takes of a run's settings (config/settings.h: stream_settings).
struct StreamSettings {
  int width = 512, height = 512;
  bool write_images = true;        // false for `output none` (a movie only)
  std::vector<std::string> views;  // each view's name, in order; "" for the single one
  std::string movie;               // the movie's file; "" for none
  int movie_fps = 24;
  int pad = 9;                   // digits of the zero-padded step in file names
  bool depth_channel = false;    // EXR: a Z channel
  bool ambient_channel = false;  // EXR: an AO channel
  int compression = 1;           // PNG deflate level
};

// The facts of one view of a frame that its manifest line records.
struct FrameFacts {
  long long step = 0;
  double time = 0;
  std::string view;      // "" for the single view of a deck without `views`
  size_t particles = 0;  // drawn (past the mask, not left out), over all ranks
  PackCounts counts;     // what was left out or drawn grey, over all ranks
  double volume_ms = 0, draw_ms = 0, composite_ms = 0;
  double wait_ms = 0;  // agreements between ranks: waiting for the slowest one
  // The parts of volume and draw, by name (pack, reduce, mips, ...), for the manifest.
  std::vector<std::pair<const char*, double>> parts;
  // What the simulation paid for the view (the frame's first view: from the start of
  // osao_execute) up to the hand-off to the writer; -1 when not measured.
  double frame_ms = -1;
  // World units per pixel of the written picture (the scale bar's); 0 for a perspective view.
  double pixel_size = 0;
  double rest_ms() const { return frame_ms - (volume_ms + draw_ms + composite_ms + wait_ms); }
};

// What ImageStream::add did.
struct Written {
  std::string file;     // the image file ("" with `output none`)
  double write_ms = 0;  // encoding and writing it
  std::string warning;  // the movie stopped (the image files go on), else ""
};

// The image file or its manifest line could not be written (full disk, vanished or read-only
// directory): nothing of the frame is left, and the output is blocked until probe() says
// otherwise.
struct OutputBlocked : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// The steps and views a manifest lists, 8 bytes each (as a std::set of pairs, an earlier run's
// manifest of 20 million short lines took 1.7 GB at a restart): a 64-bit hash of each, sorted,
// the newest in a short unsorted tail merged in when it grows. A hash found says "perhaps
// listed": the line is then looked for in the file itself (write_line), so that two frames that
// share a hash cost a rewrite, never a lost line.
class ListedFrames {
 public:
  static uint64_t key(long long step, const std::string& view);
  // Reading a manifest: room for its `lines`, then read() each line's key, then sort().
  void start(size_t lines);
  void read(uint64_t key);
  void sort();
  // A frame listed since.
  void add(uint64_t key);
  bool has(uint64_t key) const;

 private:
  void merge();
  std::vector<uint64_t> sorted_, recent_;
};

class ImageStream {
 public:
  // Frames go to `pattern` (see open_images; not with `output none`), and the movie, when the
  // settings ask for one, to ffmpeg started now. std::runtime_error says what cannot be done.
  ImageStream(const StreamSettings& settings, const std::string& pattern);
  ~ImageStream();
  ImageStream(const ImageStream&) = delete;
  ImageStream& operator=(const ImageStream&) = delete;

  // Frames go to `pattern` from now on (osao-render: one per input file): its directory made
  // and checked, its manifest (manifest_name) claimed, read or created, and listed for the
  // viewer page, which is written. std::runtime_error; a manifest that another live stream
  // writes is refused, naming that stream.
  void open_images(const std::string& pattern);
  // One view's picture: the file, then its manifest line (a listed frame is always there), and
  // the movie's frame when `movie_frame`. A step and view written before (a step rendered
  // again) replaces its file and its line. Throws OutputBlocked when the image or its line
  // cannot be written, std::runtime_error when the movie is all there is and it failed.
  Written add(const FrameImage& image, const FrameFacts& facts, bool movie_frame);
  // While the output is blocked: "" once the directory takes a frame as large as the largest
  // written (and the viewer page is back if it went), else the message of the skipped frame.
  std::string probe();
  // Ends the movie: "" if it was finished well (or there is none), else why not.
  std::string finish();
  // The frames of the movie that finish() put in place; 0 without one.
  long long movie_frames() const;

  bool has_movie() const { return movie_ != nullptr; }
  // Said once at set-up when the movie replaces a file that was there ("" otherwise).
  std::string movie_note() const;
  // Said once at set-up when the manifest lists an earlier run's frames: how many, which steps,
  // and those of files this pattern does not name (another format or separator) ("" if none).
  const std::string& earlier_note() const { return earlier_note_; }
  // What of a picture add() reads besides the colour (EXR channels).
  bool reads_depth() const;
  bool reads_ambient() const;

 private:
  void open_movie(const std::string& pattern);
  void write_page();
  void take_back();
  void refuse_foreign_files() const;
  void read_manifest();
  void list_stream();
  void write_line(long long step, const std::string& view, const std::string& line,
                  const std::string& file);
  std::string manifest_line(const FrameFacts& facts, const std::string& file,
                            double write_ms) const;

  const StreamSettings settings_;
  std::string pattern_, manifest_;
  std::unique_ptr<OutputDir> dir_;
  std::unique_ptr<OutputDir::Claim> claim_;  // the manifest is this stream's alone
  std::unique_ptr<Movie> movie_;
  size_t frame_bytes_ = 0;  // the largest frame file written so far
  // What open_images made, taken back at the stream's end if it wrote no frame (a set-up that
  // failed after it: out of descriptors, a movie refused, a LAMMPS error at init), so that a
  // run that drew nothing leaves nothing: a manifest, a list of streams or a page that were not
  // there, its line in a list that was.
  struct Made {
    bool manifest = false, list = false, listed = false, page = false;
  } made_;
  bool kept_ = false;  // a frame was written: its files stay
  // The steps and views the manifest lists (a step drawn again has its line replaced). The
  // lines themselves stay in the file: an earlier run's manifest costs 8 bytes a line.
  ListedFrames listed_;
  std::string earlier_note_;  // read_manifest's
};

// The output file name for `step`: `*` replaced by the step, zero-padded to `pad` digits (as LAMMPS
// `dump image` pads with `dump_modify pad`; 0: not padded). A pattern without `*` is refused at
// parse time. A named view goes before the step: frames/melt.*.png ->
// frames/melt.front.000000100.png.
std::string output_name(const std::string& pattern, long long step, const std::string& view = "",
                        int pad = 9);

// True if `path` is one of the stream's own files: a frame of `pattern` (any step or view), its
// manifest (manifest_name), lock, viewer page or list of streams.
bool names_a_stream_file(const std::string& path, const std::string& pattern);

// The deck's `log`: null for none, stdout for screen (and /dev/stdout), stderr for /dev/stderr,
// else the file opened for appending (the caller closes it): a regular file, a terminal or
// /dev/null, never a symbolic link, a FIFO, one of the stream's own files (`pattern`'s,
// `movie`'s) or one of `inputs` (osao-render's particle files, topology and deck), each refused
// with std::runtime_error saying why.
FILE* open_log_file(const std::string& log, const std::string& pattern, const std::string& movie,
                    const std::vector<std::string>& inputs = {});

// One picture to a file, atomically, outside any stream (tests, benchmarks); returns its size.
size_t write_image(const std::string& path, const FrameImage& image,
                   const ImageWriteOptions& options = {});

// `s` as the inside of a JSON string: quotes, backslashes and control bytes escaped, and bytes
// that are not UTF-8 replaced by U+FFFD, so that every line the manifest gets is valid JSON.
std::string json_string(const std::string& s);
// Where the first byte of `s` that is not UTF-8 is, or std::string::npos if it is all UTF-8.
size_t first_non_utf8(const std::string& s);

}  // namespace osao
