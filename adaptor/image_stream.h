// Every file a frame leaves behind: the image (written atomically), its line in the manifest,
// the viewer page next to them, the movie, and the probe that finds out when a blocked output
// directory takes frames again. Rank 0 only; knows nothing of the run that feeds it. The C API
// (through adaptor/run.h) and osao-render both write through it.
#pragma once

#include <memory>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "clock.h"

#include "frame.h"
#include "image_io.h"
#include "output_dir.h"
#include "particles.h"

namespace osao {

class Movie;
struct Settings;

// The facts of one view of a frame that its manifest line records.
struct FrameFacts {
  long long step = 0;
  double time = 0;
  std::string view;      // "" for the single view of a deck without `views`
  size_t particles = 0;  // over all ranks
  PackCounts counts;     // what was left out or drawn grey, over all ranks
  double volume_ms = 0, draw_ms = 0, composite_ms = 0;
  double wait_ms = 0;  // agreements between ranks: waiting for the slowest one
  // The parts of volume and draw, by name (pack, reduce, mips, ...), for the manifest.
  std::vector<std::pair<const char*, double>> parts;
  // When this view's line began (the frame, for its first view): the manifest's "frame" is the
  // time from there to the line, and "rest" what the stages above and the write leave of it.
  Clock::time_point started{};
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

class ImageStream {
 public:
  // Frames go to `pattern` (see open_images; not with `output none`), and the movie, when the
  // settings ask for one, to ffmpeg started now. std::runtime_error says what cannot be done.
  ImageStream(const Settings& settings, const std::string& pattern);
  ~ImageStream();
  ImageStream(const ImageStream&) = delete;
  ImageStream& operator=(const ImageStream&) = delete;

  // Frames go to `pattern` from now on (osao-render: one per input file): its directory made
  // and checked, the manifest created if missing, the viewer page written. std::runtime_error.
  void open_images(const std::string& pattern);
  // One view's picture: the file, then its manifest line (a listed frame is always there), and
  // the movie's frame when `movie_frame`. Throws OutputBlocked when the image or its line cannot
  // be written, std::runtime_error when the movie is all there is and it failed.
  Written add(const FrameImage& image, const FrameFacts& facts, bool movie_frame);
  // While the output is blocked: "" once the directory takes a frame as large as the largest
  // written (and the viewer page is back if it went), else the message of the skipped frame.
  std::string probe();
  // Ends the movie: "" if it was finished well (or there is none), else why not.
  std::string finish();

  bool has_movie() const { return movie_ != nullptr; }

 private:
  void write_page();
  std::string manifest_line(const FrameFacts& facts, const std::string& file,
                            double write_ms) const;

  const Settings& settings_;
  std::string pattern_;
  std::unique_ptr<OutputDir> dir_;
  std::unique_ptr<Movie> movie_;
  size_t frame_bytes_ = 0;  // the largest frame file written so far
};

// One picture to a file, atomically, outside any stream (tests, benchmarks); returns its size.
size_t write_image(const std::string& path, const FrameImage& image,
                   const ImageWriteOptions& options = {});

// `s` as the inside of a JSON string: quotes, backslashes and control bytes escaped, and bytes
// that are not UTF-8 replaced by U+FFFD, so that every line the manifest gets is valid JSON.
std::string json_string(const std::string& s);

}  // namespace osao
