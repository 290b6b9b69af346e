// A stand-in for the fmt/format.h that Debian's liblammps-dev headers include but do not ship.
//
// LAMMPS 7Jan2022 bundles fmt 7 in the inline namespace fmt::v7_lmp. Its headers name only
// fmt::string_view and fmt::format_args in declarations, and call fmt::make_args_checked in
// the bodies of function templates (error->all(file, line, format, args...),
// utils::logmesg(lmp, format, args...)). Declaring those lets the headers compile. The
// formatting templates must never be instantiated: call only the std::string overloads
// (error->all(FLERR, std::string), utils::logmesg(lmp, std::string)). If one is instantiated
// by mistake, the link fails (make_args_checked is declared, never defined), so the mistake
// cannot reach a run.
//
// Put this directory first on the include path of the LAMMPS parts only; never install it.
#ifndef OSAO_LAMMPS_FMT_SHIM_H
#define OSAO_LAMMPS_FMT_SHIM_H

#include <cstddef>
#include <type_traits>

namespace fmt {
inline namespace v7_lmp {

template <typename Char> class basic_string_view {
public:
  constexpr basic_string_view() noexcept : data_(nullptr), size_(0) {}
  constexpr basic_string_view(const Char *s, std::size_t n) noexcept : data_(s), size_(n) {}
  constexpr const Char *data() const noexcept { return data_; }
  constexpr std::size_t size() const noexcept { return size_; }

private:
  const Char *data_;
  std::size_t size_;
};

using string_view = basic_string_view<char>;

// The real one is basic_format_args<format_context>; only its name is used in declarations.
class format_args;

// Declared, never defined: see above.
template <typename... Args, typename S>
format_args make_args_checked(const S &format_str, const std::remove_reference_t<Args> &...args);

}    // namespace v7_lmp
}    // namespace fmt

#endif
