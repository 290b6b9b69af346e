#include "text.h"

#include "file_kind.h"

#include <ft2build.h>
#include FT_FREETYPE_H

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <stdexcept>

namespace osao {

namespace {

// The next code point of UTF-8 `s` at `i` (advanced); U+FFFD for a malformed sequence.
uint32_t next_code_point(const std::string& s, size_t& i) {
  const unsigned char c = static_cast<unsigned char>(s[i++]);
  if (c < 0x80) return c;
  const int extra = c >= 0xf0 ? 3 : c >= 0xe0 ? 2 : c >= 0xc0 ? 1 : -1;
  if (extra < 0) return 0xfffd;
  uint32_t code = c & (0x3f >> extra);
  for (int k = 0; k < extra; ++k) {
    if (i >= s.size() || (static_cast<unsigned char>(s[i]) & 0xc0) != 0x80) return 0xfffd;
    code = code << 6 | (static_cast<unsigned char>(s[i++]) & 0x3f);
  }
  return code;
}

void append_utf8(std::string& out, uint32_t code) {
  if (code < 0x80) {
    out += char(code);
    return;
  }
  const int extra = code < 0x800 ? 1 : code < 0x10000 ? 2 : 3;
  const uint32_t lead = (0xff00u >> (extra + 1)) & 0xffu;  // 110xxxxx, 1110xxxx, 11110xxx
  out += char(lead | (code >> (6 * extra)));
  for (int k = extra - 1; k >= 0; --k) out += char(0x80 | ((code >> (6 * k)) & 0x3f));
}

}  // namespace

const char* default_font_file() {
  return "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf";
}

struct TextRenderer::Face {
  FT_Library library = nullptr;
  FT_Face face = nullptr;
  ~Face() {
    if (face) FT_Done_Face(face);
    if (library) FT_Done_FreeType(library);
  }
};

TextRenderer::TextRenderer(const std::string& font_file) : face_(std::make_unique<Face>()) {
  if (FT_Init_FreeType(&face_->library))
    throw std::runtime_error("FreeType could not be initialized");
  // FreeType opens the name with a blocking open: a FIFO there would hold set-up for ever.
  const int fd = ::open(font_file.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
  struct stat st {};
  int error = fd < 0 ? errno : ::fstat(fd, &st) != 0 ? errno : 0;
  if (fd >= 0) ::close(fd);
  if (error == ENXIO && ::stat(font_file.c_str(), &st) == 0) error = 0;  // a socket: said below
  if (!error && !S_ISREG(st.st_mode))
    throw std::runtime_error("the font '" + font_file + "' is " + file_kind(st.st_mode) +
                             ", not a regular file: give a TrueType or OpenType file with `font "
                             "FILE`");
  if (error || FT_New_Face(face_->library, font_file.c_str(), 0, &face_->face))
    throw std::runtime_error("cannot read the font '" + font_file +
                             "' (a TrueType or OpenType file; Debian's fonts-dejavu-core has " +
                             default_font_file() + "): give another with `font FILE`");
}

TextRenderer::~TextRenderer() = default;

void TextRenderer::set_size(int pixels) {
  if (pixels == size_) return;
  FT_Set_Pixel_Sizes(face_->face, 0, FT_UInt(pixels));
  size_ = pixels;
}

const TextRenderer::Glyph& TextRenderer::glyph(uint32_t code, int pixels) {
  auto [it, fresh] = glyphs_.try_emplace({pixels, code});
  if (!fresh) return it->second;
  set_size(pixels);
  FT_Face f = face_->face;
  // FreeType loads glyph 0 (.notdef, a box) for a code point the font lacks, without an error.
  if (FT_Get_Char_Index(f, code) == 0 && code >= 0x20 &&
      std::find(missing_.begin(), missing_.end(), code) == missing_.end())
    missing_.push_back(code);
  if (FT_Load_Char(f, code, FT_LOAD_RENDER) && FT_Load_Char(f, 0xfffd, FT_LOAD_RENDER))
    return it->second;  // neither it nor the replacement: an empty advance
  const FT_GlyphSlot g = f->glyph;
  Glyph& out = it->second;
  out.left = g->bitmap_left, out.top = g->bitmap_top;
  out.width = int(g->bitmap.width), out.rows = int(g->bitmap.rows);
  out.advance = int(g->advance.x >> 6);
  out.coverage.resize(size_t(out.width) * out.rows);
  for (int r = 0; r < out.rows; ++r)
    std::copy_n(g->bitmap.buffer + r * g->bitmap.pitch, out.width,
                out.coverage.begin() + size_t(r) * out.width);
  return out;
}

std::string TextRenderer::take_missing() {
  std::string out;
  for (uint32_t code : missing_) append_utf8(out, code);
  missing_.clear();
  return out;
}

TextRenderer::Extent TextRenderer::measure(const std::string& text, int pixels) {
  Extent e;
  for (size_t i = 0; i < text.size();) e.width += glyph(next_code_point(text, i), pixels).advance;
  set_size(pixels);
  e.ascent = int(face_->face->size->metrics.ascender >> 6);
  e.descent = int(-(face_->face->size->metrics.descender >> 6));
  return e;
}

void TextRenderer::draw(FrameImage& image, const std::string& text, int pixels, int x, int top,
                        const std::array<float, 3>& rgb) {
  const int baseline = top + measure(text, pixels).ascent;
  int pen = x;
  for (size_t i = 0; i < text.size();) {
    const Glyph& g = glyph(next_code_point(text, i), pixels);
    for (int r = 0; r < g.rows; ++r) {
      const int row = baseline - g.top + r;
      if (row < 0 || row >= image.height) continue;
      for (int c = 0; c < g.width; ++c) {
        const int col = pen + g.left + c;
        const unsigned a = g.coverage[size_t(r) * g.width + c];
        if (col < 0 || col >= image.width || a == 0) continue;
        uint8_t* p = &image.rgba[4 * (size_t(row) * image.width + col)];
        for (int k = 0; k < 3; ++k) {
          const float v = rgb[k] * 255.0f * a + float(p[k]) * float(255 - a);
          p[k] = uint8_t(std::lround(v / 255.0f));
        }
      }
    }
    pen += g.advance;
  }
}

}  // namespace osao
