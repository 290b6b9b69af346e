// Text in the pictures (labels, the legend, the scale bar): FreeType rasterizes a TrueType font
// (Debian's fonts-dejavu-core), its glyphs kept per pixel size, and strings are blended into an
// RGBA picture by the glyphs' coverage, so they stay sharp at any picture size.
#pragma once

#include <array>
#include <map>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "frame.h"
#include "osao_export.h"

namespace osao {

// The font osao draws with unless told otherwise (`font FILE`).
OSAO_EXPORT const char* default_font_file();

class OSAO_EXPORT TextRenderer {
 public:
  // Opens the font; std::runtime_error naming the file and what to do when it cannot.
  explicit TextRenderer(const std::string& font_file);
  ~TextRenderer();
  TextRenderer(const TextRenderer&) = delete;
  TextRenderer& operator=(const TextRenderer&) = delete;

  struct Extent {
    int width = 0;   // pixels from the pen's start to the end of the last glyph's advance
    int ascent = 0;  // above the baseline, and below it: the font's, at this size
    int descent = 0;
  };
  // `text` (UTF-8) at a height of `pixels` (the font's em).
  Extent measure(const std::string& text, int pixels);
  // Draws `text` with the top of its line box at (x, top) (rows from the top of the picture) in
  // `rgb`, each pixel blended by the glyph's coverage; what falls outside the picture is cut.
  void draw(FrameImage& image, const std::string& text, int pixels, int x, int top,
            const std::array<float, 3>& rgb);
  // The characters measured or drawn since the last call that the font has no glyph for (drawn
  // as its box, .notdef), as UTF-8 in the order first met.
  std::string take_missing();

 private:
  struct Glyph {
    int left = 0, top = 0, width = 0, rows = 0, advance = 0;  // pixels, FreeType's metrics
    std::vector<uint8_t> coverage;                            // rows x width
  };
  const Glyph& glyph(uint32_t code, int pixels);
  void set_size(int pixels);

  struct Face;
  std::unique_ptr<Face> face_;
  std::map<std::pair<int, uint32_t>, Glyph> glyphs_;  // (pixels, code point)
  int size_ = 0;                                      // the face's current pixel size
  std::vector<uint32_t> missing_;                     // code points without a glyph, untaken
};

}  // namespace osao
