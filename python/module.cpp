// osao._osao: the C API (osao.h) for Python. numpy arrays are described in place, as the C API
// takes them (a pointer and a byte stride each); only what it cannot read as it is gets converted,
// once, and Particles.copies names it. The Python side (osao/__init__.py) builds the deck from
// keyword arguments and turns the statuses into the exceptions defined here.
#include <osao/osao.h>
#include <osao/osao_query.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <pthread.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <csignal>
#include <cstdint>
#include <cstring>
#include <exception>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <utility>
#include <vector>

// The element table `element` reads (libosao exports it): the bridges leave out atoms whose
// symbol it lacks instead of failing the whole deck on one of them.
#include "palette.h"

namespace py = pybind11;

namespace {

// osao.Error and its kinds: each also derives from the Python exception a caller would catch
// for such a failure (ValueError for bad settings and arrays, OSError for output).
struct Exceptions {
  PyObject* base = nullptr;
  PyObject* by_status[8] = {};  // indexed by osao_status; OK and SKIPPED stay null
  PyObject* frame_warning = nullptr;
};
Exceptions exceptions;

PyObject* new_exception(py::module_& m, const char* name, PyObject* bases, const char* doc) {
  const std::string qualified = std::string("osao.") + name;
  PyObject* type = PyErr_NewExceptionWithDoc(qualified.c_str(), doc, bases, nullptr);
  if (!type) throw py::error_already_set();
  m.add_object(name, py::handle(type));
  return type;
}

void make_exceptions(py::module_& m) {
  exceptions.base = new_exception(m, "Error", PyExc_Exception,
                                  "An osao call failed; .status is the osao_status value.");
  PyObject_SetAttrString(exceptions.base, "status", PyLong_FromLong(OSAO_ERROR_INTERNAL));
  struct Kind {
    osao_status status;
    const char* name;
    PyObject* python_base;
    const char* doc;
  };
  const Kind kinds[] = {
      {OSAO_ERROR_DECK, "DeckError", PyExc_ValueError, "A setting or the deck is wrong."},
      {OSAO_ERROR_ARGUMENT, "ArgumentError", PyExc_ValueError,
       "Arrays, box or step that osao cannot take, or a closed Context."},
      {OSAO_ERROR_GL, "GLError", PyExc_RuntimeError, "No EGL display or OpenGL 4.5 context."},
      {OSAO_ERROR_IO, "OutputError", PyExc_OSError,
       "An image, the manifest or the output directory cannot be written."},
      {OSAO_ERROR_MPI, "MPIError", PyExc_RuntimeError, "An MPI call or another rank failed."},
      {OSAO_ERROR_INTERNAL, "InternalError", PyExc_RuntimeError, "A bug in osao: please report."},
  };
  for (const Kind& k : kinds) {
    PyObject* bases = PyTuple_Pack(2, exceptions.base, k.python_base);
    PyObject* type = new_exception(m, k.name, bases, k.doc);
    Py_DECREF(bases);
    PyObject_SetAttrString(type, "status", PyLong_FromLong(k.status));
    exceptions.by_status[k.status] = type;
  }
  exceptions.frame_warning =
      new_exception(m, "FrameWarning", PyExc_UserWarning,
                    "A frame was skipped, or drawn without some particles; the run goes on.");
}

// osao's text as Python text: paths and quoted file contents may hold bytes that are not UTF-8,
// kept as surrogates (as os.fsdecode does) so that a message never fails to be one.
py::str text(const std::string& bytes) {
  PyObject* s =
      PyUnicode_DecodeUTF8(bytes.data(), static_cast<Py_ssize_t>(bytes.size()), "surrogateescape");
  if (!s) throw py::error_already_set();
  return py::reinterpret_steal<py::str>(s);
}

// The same as UTF-8 that Python's C functions taking char* accept (bytes that are not UTF-8
// written as \xNN).
std::string printable(const std::string& bytes) {
  py::object s = py::reinterpret_steal<py::object>(PyUnicode_DecodeUTF8(
      bytes.data(), static_cast<Py_ssize_t>(bytes.size()), "backslashreplace"));
  if (!s) throw py::error_already_set();
  return PyUnicode_AsUTF8(s.ptr());
}

[[noreturn]] void raise(osao_status status, const std::string& message) {
  PyObject* type = status >= OSAO_ERROR_DECK && status <= OSAO_ERROR_INTERNAL
                       ? exceptions.by_status[status]
                       : exceptions.by_status[OSAO_ERROR_INTERNAL];
  PyErr_SetObject(type, text(message).ptr());
  throw py::error_already_set();
}

// Deck text and paths go to C as NUL-terminated strings: a NUL inside would end them early and
// drop what follows without a word.
void refuse_nul(const std::string& s, const char* what) {
  const size_t at = s.find('\0');
  if (at != std::string::npos)
    raise(OSAO_ERROR_DECK,
          std::string(what) + " holds a NUL byte (at byte " + std::to_string(at) + "); remove it");
}

// osao's messages name the C API's fields; from Python they name execute's arguments.
std::string python_words(std::string message) {
  static const std::pair<const char*, const char*> words[] = {
      {"osao_particles.scalar is NULL", "execute(...) was given no scalar= (a value per particle)"},
  };
  for (const auto& [c, python] : words)
    for (size_t at = message.find(c); at != std::string::npos; at = message.find(c, at))
      message.replace(at, std::strlen(c), python), at += std::strlen(python);
  return message;
}

[[noreturn]] void argument_error(const std::string& message) {
  raise(OSAO_ERROR_ARGUMENT, message);
}

// ---- arrays ------------------------------------------------------------------------------

// A numpy array's element kind in the terms of the C API.
bool is_real(const py::dtype& d) {
  return d.kind() == 'f' && (d.itemsize() == 4 || d.itemsize() == 8);
}

// Whether osao can read the array where it is: native byte order, elements aligned and, along
// each axis longer than one, a non-negative stride that is a whole number of elements, at least
// one apart along `spaced` axes (the C API's strides from one particle to the next).
bool readable(const py::array& a, std::initializer_list<int> spaced) {
  const auto item = static_cast<py::ssize_t>(a.itemsize());
  if (!a.dtype().attr("isnative").cast<bool>()) return false;
  if (reinterpret_cast<std::uintptr_t>(a.data()) % static_cast<std::uintptr_t>(item)) return false;
  for (py::ssize_t k = 0; k < a.ndim(); ++k) {
    const py::ssize_t s = a.strides(k);
    if (a.shape(k) <= 1) continue;
    if (s < 0 || s % item) return false;
    if (s < item && std::find(spaced.begin(), spaced.end(), int(k)) != spaced.end()) return false;
  }
  return true;
}

// The stride handed to C along axis k: an axis of at most one element may have any stride
// (numpy gives 0 to a broadcast one), which C would refuse as shorter than an element.
size_t stride_of(const py::array& a, int k, size_t at_least) {
  return a.shape(k) <= 1 ? at_least : static_cast<size_t>(a.strides(k));
}

std::string describe(const py::array& a) {
  std::string shape = "(";
  for (py::ssize_t i = 0; i < a.ndim(); ++i)
    shape += (i ? ", " : "") + std::to_string(a.shape(i)) + (a.ndim() == 1 ? "," : "");
  return shape + ") of " + py::str(a.dtype()).cast<std::string>();
}

// Refuses arrays whose elements are not numbers; returns whether the kind is integer, float.
void check_numeric(const py::array& a, const char* what, bool integers_only) {
  const char kind = a.dtype().kind();
  const bool ok =
      integers_only ? (kind == 'i' || kind == 'u') : (kind == 'i' || kind == 'u' || kind == 'f');
  if (!ok)
    raise(OSAO_ERROR_ARGUMENT, std::string(what) + " must hold " +
                                   (integers_only ? "integers" : "real numbers") +
                                   "; got an array " + describe(a));
}

// The description of one frame's particles, and the arrays it points into (the caller's, or a
// converted copy where the C API cannot read them as they are).
class Particles {
 public:
  Particles(const py::object& positions, const py::object& types, const py::object& radii,
            const py::object& scalar, const py::object& mask, const py::object& opacity) {
    take_positions(positions);
    if (!types.is_none()) take_types(types);
    if (!radii.is_none()) take_real(radii, "radii", c_.radius, c_.radius_stride);
    if (!scalar.is_none()) take_real(scalar, "scalar", c_.scalar, c_.scalar_stride);
    if (!mask.is_none()) take_mask(mask);
    if (!opacity.is_none()) take_opacity(opacity);
  }

  const osao_particles& c() const { return c_; }
  const float* opacity() const { return opacity_; }  // osao_set_opacity's, or null
  size_t opacity_stride() const { return opacity_stride_; }
  size_t count() const { return c_.count; }
  py::tuple copies() const {
    std::vector<std::string> once;
    for (const std::string& c : copies_)
      if (std::find(once.begin(), once.end(), c) == once.end()) once.push_back(c);
    return py::cast(once);
  }
  std::string dtype() const { return c_.real == OSAO_FLOAT64 ? "float64" : "float32"; }
  // Where osao reads each array: the caller's own data unless `copies` names it.
  py::dict addresses() const {
    py::dict d;
    auto put = [&](const char* name, const void* p) {
      if (p) d[name] = reinterpret_cast<std::uintptr_t>(p);
    };
    put("x", c_.x), put("y", c_.y), put("z", c_.z), put("types", c_.type);
    put("radii", c_.radius), put("scalar", c_.scalar), put("mask", c_.mask);
    put("opacity", opacity_);
    return d;
  }

 private:
  // N x 3 of float32 or float64, any strides (x, y, z one column stride apart, a row stride
  // from particle to particle), or three 1-D arrays of one dtype and stride.
  void take_positions(const py::object& positions) {
    if (py::isinstance<py::tuple>(positions)) {  // a list of 3 arrays is 3 particles
      py::sequence s = positions;
      if (s.size() == 3) {
        if (py::isinstance<py::array>(s[0]) && py::isinstance<py::array>(s[1]) &&
            py::isinstance<py::array>(s[2]))
          return take_columns(s);
        // A tuple of three sequences (lists) is x, y and z too, as a tuple of arrays is: read
        // as rows it was three particles whose coordinates were the columns' first values.
        // Three sequences of three numbers each read either way, so they are refused.
        const py::array whole = py::array::ensure(positions);
        if (whole && whole.ndim() == 2 && whole.shape(1) == 3)
          argument_error(
              "positions: a tuple of three sequences of 3 numbers each could be three "
              "particles (rows) or x, y and z of three particles (columns); pass an N x 3 numpy "
              "array for rows (np.array(positions)), or x, y and z as a tuple of three numpy "
              "arrays for columns");
        return take_columns(s);
      }
    }
    py::array a = as_array(positions, "positions");
    if (a.ndim() != 2 || a.shape(1) != 3) {
      std::string hint = a.ndim() == 2 && a.shape(0) == 3
                             ? " (for 3 rows x, y, z pass them as a tuple: tuple(positions))"
                             : "";
      argument_error("positions must be an N x 3 array, or three 1-D arrays (x, y, z); got " +
                     describe(a) + hint);
    }
    check_numeric(a, "positions", false);
    if (!is_real(a.dtype()) || !readable(a, {0})) a = convert(a, "positions");
    const char* base = static_cast<const char*>(a.data());
    set_real(a.dtype());
    c_.count = static_cast<size_t>(a.shape(0));
    c_.x = base;
    c_.y = base + a.strides(1);
    c_.z = base + 2 * a.strides(1);
    c_.position_stride = stride_of(a, 0, 3 * a.itemsize());
    keep_.push_back(a);
  }

  void take_columns(const py::sequence& s) {
    py::array col[3];
    const char* names[3] = {"positions[0] (x)", "positions[1] (y)", "positions[2] (z)"};
    for (int k = 0; k < 3; ++k) {
      col[k] = as_array(s[k], names[k]);
      if (col[k].ndim() != 1)
        argument_error("positions as three arrays: each must be 1-D; " + std::string(names[k]) +
                       " is " + describe(col[k]));
      check_numeric(col[k], names[k], false);
    }
    if (col[1].shape(0) != col[0].shape(0) || col[2].shape(0) != col[0].shape(0))
      argument_error("positions as three arrays: x, y and z have " +
                     std::to_string(col[0].shape(0)) + ", " + std::to_string(col[1].shape(0)) +
                     " and " + std::to_string(col[2].shape(0)) + " elements; they must match");
    bool alike = is_real(col[0].dtype());
    for (int k = 0; k < 3; ++k)
      alike = alike && readable(col[k], {0}) && col[k].dtype().equal(col[0].dtype()) &&
              stride_of(col[k], 0, 1) == stride_of(col[0], 0, 1);
    if (!alike) {
      // One dtype and stride for all three: the widest real type, contiguous.
      for (int k = 0; k < 3; ++k) col[k] = convert(col[k], names[k], py::dtype("float64"));
    }
    set_real(col[0].dtype());
    c_.count = static_cast<size_t>(col[0].shape(0));
    c_.x = col[0].data(), c_.y = col[1].data(), c_.z = col[2].data();
    c_.position_stride = stride_of(col[0], 0, col[0].itemsize());
    for (auto& c : col) keep_.push_back(c);
  }

  // The object as a numpy array: itself where it is one, else numpy's reading of it (a copy).
  py::array as_array(const py::handle& obj, const char* what) {
    refuse_masked(obj, what);
    if (py::isinstance<py::array>(obj)) return py::reinterpret_borrow<py::array>(obj);
    py::array a = py::array::ensure(obj);
    if (!a || a.dtype().kind() == 'O')
      argument_error(std::string(what) +
                     " must be a numpy array (or a sequence numpy reads), not " +
                     py::str(py::type::of(obj).attr("__name__")).cast<std::string>());
    copies_.push_back(what);
    return a;
  }

  // A numpy masked array with elements masked: its data would be read as it is, the masked
  // elements drawn (or coloured) as any other. Refused, saying what to pass; one with nothing
  // masked is its data.
  static void refuse_masked(const py::handle& obj, const char* what) {
    // Looked up once, kept for the process (a step not rendered must stay cheap).
    static PyObject* masked_type = [] {
      try {
        return py::object(py::module_::import("numpy.ma").attr("MaskedArray")).release().ptr();
      } catch (py::error_already_set&) {
        return static_cast<PyObject*>(nullptr);
      }
    }();
    if (!masked_type || !PyObject_IsInstance(obj.ptr(), masked_type)) return;
    const size_t masked = py::module_::import("numpy.ma").attr("count_masked")(obj).cast<size_t>();
    if (masked == 0) return;
    argument_error(std::string(what) + " is a numpy masked array with " + std::to_string(masked) +
                   " elements masked, which osao would read and draw as any other: pass its "
                   "data (a.filled(...) or a.data) and leave the particles out with mask= (True "
                   "where drawn: ~np.ma.getmaskarray(a), for positions .any(axis=1) of it)");
  }

  // A per-particle 1-D array of `count` elements.
  py::array per_particle(const py::object& obj, const char* what) {
    py::array a = as_array(obj, what);
    if (a.ndim() != 1 || static_cast<size_t>(a.shape(0)) != c_.count)
      argument_error(std::string(what) + " must be a 1-D array of " + std::to_string(c_.count) +
                     " elements (one per particle); got " + describe(a));
    return a;
  }

  void take_types(const py::object& obj) {
    py::array a = per_particle(obj, "types");
    check_numeric(a, "types", true);
    if (!(a.dtype().kind() == 'i' && a.itemsize() == 4) || !readable(a, {0})) {
      // Other integer widths or orders: checked to fit, then converted once.
      py::module_ np = py::module_::import("numpy");
      const bool fits =
          c_.count == 0 || (np.attr("all")(a.attr("__ge__")(INT32_MIN)).cast<bool>() &&
                            np.attr("all")(a.attr("__le__")(INT32_MAX)).cast<bool>());
      if (!fits)
        argument_error("types: values from " + py::str(np.attr("min")(a)).cast<std::string>() +
                       " to " + py::str(np.attr("max")(a)).cast<std::string>() +
                       " do not fit a 32-bit atom type");
      a = convert(a, "types", py::dtype("int32"));
    }
    c_.type = static_cast<const int32_t*>(a.data());
    c_.type_stride = stride_of(a, 0, sizeof(int32_t));
    keep_.push_back(a);
  }

  // Radii and scalars share the positions' element type (one osao_real for all).
  void take_real(const py::object& obj, const char* what, const void*& data, size_t& stride) {
    py::array a = per_particle(obj, what);
    check_numeric(a, what, false);
    const py::dtype want(c_.real == OSAO_FLOAT64 ? "float64" : "float32");
    if (!a.dtype().equal(want) || !readable(a, {0})) a = convert(a, what, want);
    data = a.data();
    stride = stride_of(a, 0, a.itemsize());
    keep_.push_back(a);
  }

  void take_mask(const py::object& obj) {
    py::array a = per_particle(obj, "mask");
    const char kind = a.dtype().kind();
    if (!((kind == 'b' || kind == 'u' || kind == 'i') && a.itemsize() == 1) || !readable(a, {0})) {
      if (kind != 'b' && kind != 'u' && kind != 'i')
        argument_error("mask must hold booleans (or integers, non-zero: drawn); got " +
                       describe(a));
      a = py::array(py::module_::import("numpy").attr("ascontiguousarray")(a, "bool"));
      copies_.push_back("mask");
    }
    c_.mask = static_cast<const uint8_t*>(a.data());
    c_.mask_stride = stride_of(a, 0, 1);
    keep_.push_back(a);
  }

  // Opacities are float32 whatever the positions' type (osao_set_opacity).
  void take_opacity(const py::object& obj) {
    py::array a = per_particle(obj, "opacity");
    check_numeric(a, "opacity", false);
    const py::dtype want("float32");
    if (!a.dtype().equal(want) || !readable(a, {0})) a = convert(a, "opacity", want);
    opacity_ = static_cast<const float*>(a.data());
    opacity_stride_ = stride_of(a, 0, sizeof(float));
    keep_.push_back(a);
  }

  void set_real(const py::dtype& d) { c_.real = d.itemsize() == 8 ? OSAO_FLOAT64 : OSAO_FLOAT32; }

  // A converted copy (float32 stays float32, everything else becomes float64 unless told).
  py::array convert(const py::array& a, const char* what, py::object dtype = py::none()) {
    if (dtype.is_none())  // float32 stays float32, in the machine's byte order
      dtype = is_real(a.dtype()) ? py::object(a.dtype().attr("newbyteorder")("="))
                                 : py::object(py::dtype("float64"));
    copies_.push_back(what);
    return py::array(py::module_::import("numpy").attr("ascontiguousarray")(a, dtype));
  }

  osao_particles c_{};
  const float* opacity_ = nullptr;
  size_t opacity_stride_ = sizeof(float);
  std::vector<py::array> keep_;      // alive for as long as c_ points into them
  std::vector<std::string> copies_;  // the arrays that were converted
};

// Bonds between one frame's particles (osao_bonds): an M x 2 array of 0-based particle indices
// and, optionally, a bond type each (1-based; 0: not drawn). Read in place where they are int32
// pairs of two adjacent elements; anything else converted once.
class Bonds {
 public:
  Bonds(const py::object& atoms, const py::object& types) {
    py::module_ np = py::module_::import("numpy");
    py::array a = py::array::ensure(atoms);
    if (!a || a.dtype().kind() == 'O')
      argument_error(
          "bonds must be an M x 2 array of particle indices (numpy, or a sequence numpy "
          "reads), not " +
          py::str(py::type::of(atoms).attr("__name__")).cast<std::string>());
    if (a.ndim() == 1 && a.shape(0) == 0)  // [] or np.array([]): no bonds
      a = py::array(np.attr("empty")(py::make_tuple(0, 2), "int32"));
    if (a.ndim() != 2 || a.shape(1) != 2)
      argument_error("bonds must be an M x 2 array (a pair of particle indices a row); got " +
                     describe(a));
    a = as_int32(a, "bonds");
    if (a.shape(0) > 0 && a.strides(1) != static_cast<py::ssize_t>(sizeof(int32_t)))
      a = py::array(np.attr("ascontiguousarray")(a)), copied_ = true;
    c_.count = static_cast<size_t>(a.shape(0));
    c_.atoms = static_cast<const int32_t*>(a.data());
    c_.stride = stride_of(a, 0, 2 * sizeof(int32_t));
    keep_.push_back(a);
    if (!types.is_none()) {
      py::array t = py::array::ensure(types);
      if (!t || t.ndim() != 1 || static_cast<size_t>(t.shape(0)) != c_.count)
        argument_error(
            "bond_types must be a 1-D array of " + std::to_string(c_.count) +
            " elements (one per bond); got " +
            (t ? describe(t) : py::str(py::type::of(types).attr("__name__")).cast<std::string>()));
      t = as_int32(t, "bond_types");
      c_.type = static_cast<const int32_t*>(t.data());
      c_.type_stride = stride_of(t, 0, sizeof(int32_t));
      keep_.push_back(t);
    }
  }

  // Refuses an index that is no particle of `count` (C would leave the bond out per frame).
  void check(size_t count) const {
    const char* base = reinterpret_cast<const char*>(c_.atoms);
    for (size_t k = 0; k < c_.count; ++k) {
      const auto* pair = reinterpret_cast<const int32_t*>(base + k * c_.stride);
      for (int e = 0; e < 2; ++e)
        if (pair[e] < 0 || static_cast<size_t>(pair[e]) >= count)
          argument_error("bonds[" + std::to_string(k) + "] = (" + std::to_string(pair[0]) + ", " +
                         std::to_string(pair[1]) + "): " + std::to_string(pair[e]) +
                         " is no particle index (0 to " + std::to_string(count) + " - 1)");
    }
  }

  const osao_bonds& c() const { return c_; }
  size_t count() const { return c_.count; }
  bool copied() const { return copied_; }

 private:
  py::array as_int32(py::array a, const char* what) {
    const char kind = a.dtype().kind();
    // An empty array of any kind is no bonds (numpy's empty arrays are float64 unless told).
    if (kind != 'i' && kind != 'u' && a.size() > 0)
      argument_error(std::string(what) + " must hold integers; got an array " + describe(a));
    if (!(kind == 'i' && a.itemsize() == 4) || !readable(a, {0})) {
      py::module_ np = py::module_::import("numpy");
      if (a.size() > 0 && !(np.attr("all")(a.attr("__ge__")(INT32_MIN)).cast<bool>() &&
                            np.attr("all")(a.attr("__le__")(INT32_MAX)).cast<bool>()))
        argument_error(std::string(what) + ": values beyond a 32-bit index");
      a = py::array(np.attr("ascontiguousarray")(a, "int32")), copied_ = true;
    }
    return a;
  }

  osao_bonds c_{};
  bool copied_ = false;
  std::vector<py::array> keep_;
};

// ---- the context -------------------------------------------------------------------------

osao_box make_box(const std::vector<double>& lo, const std::vector<double>& hi,
                  const std::vector<bool>& periodic, const std::vector<double>& tilt) {
  if (lo.size() != 3 || hi.size() != 3 || periodic.size() != 3 || tilt.size() != 3)
    argument_error("Box: lo, hi, periodic and tilt each take 3 values");
  osao_box b{};
  for (int a = 0; a < 3; ++a) {
    b.lo[a] = lo[a], b.hi[a] = hi[a], b.periodic[a] = periodic[a] ? 1 : 0, b.tilt[a] = tilt[a];
    if (!std::isfinite(lo[a]) || !std::isfinite(hi[a]) || !(hi[a] >= lo[a]))
      argument_error("Box: on axis " + std::to_string(a) + " lo " + std::to_string(lo[a]) +
                     " and hi " + std::to_string(hi[a]) + "; hi must be >= lo, both finite");
    if (!std::isfinite(tilt[a])) argument_error("Box: the tilt factors xy xz yz must be finite");
  }
  return b;
}

// ---- exit while other threads are inside osao ---------------------------------------------

// At exit Python lets its daemon threads run on until they next take the GIL, and then ends
// them with pthread_exit (3.11 to 3.13; 3.14 blocks them for ever). A thread inside an osao
// call holds no GIL: it went on drawing while the interpreter and then the static destructors
// (Mesa's among them) were torn down, and took the GIL back in gil_scoped_release's destructor,
// where pthread_exit's unwinding met a noexcept frame: std::terminate, SIGABRT ("terminate
// called without an active exception"). Now the exit handler (osao/__init__.py: _at_exit)
// tells osao when it begins (_exit_begins) and waits for the other threads' calls to end
// (exit_waits). A thread whose call ends then, or that makes one, closes its own contexts
// (only it can: their GL contexts are current there) and leaves the call with SystemExit, which
// ends the thread (threading says nothing of it). Once the handler has let finalization begin,
// a call that ends (one that outlasted the wait) cannot take the GIL back: its thread stays
// there, touching nothing, for the process's last moments.
class Context;

struct Exit {
  enum Phase { running, closing, closed };
  std::mutex mutex;  // phase, by and busy
  std::condition_variable changed;
  Phase phase = running;
  std::thread::id by;  // the thread that runs the exit handler
  int busy = 0;        // threads inside an osao call without the GIL (or leaving at exit)
  std::mutex contexts_mutex;
  std::vector<Context*> contexts;  // every Context alive
};

// Never destroyed: the static destructors at exit must not pull it from under a thread that
// is still in a call.
Exit*& exit_slot() {
  static Exit* e = new Exit;
  return e;
}
Exit& exit_state() {
  return *exit_slot();
}

// A forked child has the forking thread alone: the parent's other threads' calls (`busy`: a
// child's exit waited 30 s for a thread it does not have), a mutex one of them held, and their
// contexts (refused in the child) are not its. It starts afresh; the parent's state is left
// as it is, its mutexes perhaps held by threads that are not here.
void exit_state_after_fork() {
  exit_slot() = new Exit;
}

void close_contexts_of_this_thread();  // after Context

[[noreturn]] void raise_exit() {
  PyErr_SetString(PyExc_SystemExit,
                  "the interpreter is exiting: osao closed this thread's contexts and ends it");
  throw py::error_already_set();
}

// Whether this thread is to leave at its osao call (the exit handler runs in another);
// `e.mutex` held.
bool must_leave(const Exit& e) {
  return e.phase != Exit::running && std::this_thread::get_id() != e.by;
}

// Leaves the osao call at exit, without the GIL (`state`: this thread's), counted in `busy`.
// While the exit handler waits: this thread's contexts closed, the GIL taken back, SystemExit.
// Later: stays here for good.
[[noreturn]] void leave_at_exit(PyThreadState* state) {
  Exit& e = exit_state();
  bool closing;
  {
    std::lock_guard<std::mutex> lock(e.mutex);
    closing = e.phase == Exit::closing;
  }
  if (closing) close_contexts_of_this_thread();
  {
    std::unique_lock<std::mutex> lock(e.mutex);
    closing = e.phase == Exit::closing;  // not past the handler's limit meanwhile
    if (closing) {
      lock.unlock();
      PyEval_RestoreThread(state);  // the handler waits for `busy`: no finalization yet
      lock.lock();
    }
    --e.busy;
  }
  e.changed.notify_all();
  if (closing) raise_exit();
  sigset_t all;  // signals go to the threads that run (Python takes them in the main thread)
  sigfillset(&all);
  pthread_sigmask(SIG_BLOCK, &all, nullptr);
  for (;;) pause();
}

// Runs f() without the GIL, as one osao call; called with the GIL. The GIL is taken back by
// PyEval_RestoreThread outside any destructor, and, at exit, only while the exit handler waits
// for `busy` to reach 0 (before finalization), so that Python never ends the thread there.
template <class F>
void without_gil(F&& f) {
  Exit& e = exit_state();
  {
    std::unique_lock<std::mutex> lock(e.mutex);
    if (must_leave(e)) {
      if (e.phase == Exit::closed) {
        // With the GIL, which finalization needs: closed at once, without letting go of it.
        lock.unlock();
        close_contexts_of_this_thread();
        raise_exit();
      }
      ++e.busy;
      lock.unlock();
      leave_at_exit(PyEval_SaveThread());
    }
    ++e.busy;
  }
  PyThreadState* state = PyEval_SaveThread();
  std::exception_ptr failed;
  try {
    f();
  } catch (...) {
    failed = std::current_exception();
  }
  {
    std::unique_lock<std::mutex> lock(e.mutex);
    if (must_leave(e)) {
      lock.unlock();
      leave_at_exit(state);
    }
  }
  PyEval_RestoreThread(state);
  {
    std::lock_guard<std::mutex> lock(e.mutex);
    --e.busy;
  }
  e.changed.notify_all();
  if (failed) std::rethrow_exception(failed);
}

// One osao_context. Calls run without the GIL (a frame takes milliseconds; Ctrl-C is raised
// when it returns, so a frame is never cut off). What osao reports meanwhile is kept and handed
// to Python afterwards: warnings become FrameWarning, log lines go to the log handler.
class Context {
 public:
  // deck_file and deck_text: bytes (or str) or None.
  Context(const py::object& deck_file, const py::object& deck_text, int fortran_comm) {
    const std::string file = deck_file.is_none() ? "" : deck_file.cast<std::string>();
    const std::string deck = deck_text.is_none() ? "" : deck_text.cast<std::string>();
    refuse_nul(file, "the deck file's path");
    refuse_nul(deck, "the deck text");
    osao_status s = OSAO_OK;
    without_gil([&] {
      s = osao_initialize(deck_file.is_none() ? nullptr : file.c_str(),
                          deck_text.is_none() ? nullptr : deck.c_str(), fortran_comm, &ctx_);
      if (s != OSAO_OK) ctx_ = nullptr;
      draws_bonds_ = s == OSAO_OK && osao_setting_bonds(ctx_);  // asked once, here
    });
    if (s != OSAO_OK) {
      ctx_ = nullptr;
      raise(s, osao_last_error(nullptr));
    }
    try {
      osao_set_error_callback(ctx_, &Context::on_error, this);
      osao_set_log_callback(ctx_, &Context::on_log, this);
      // Rendering off (no GL, `on_error warn`): said at once, as a warning.
      const std::string why = osao_last_error(ctx_);
      if (!why.empty()) pending_.emplace_back(OSAO_ERROR_GL, why);
      deliver(OSAO_OK);
    } catch (...) {  // the warning made an error: no context is left behind, nor its lock
      osao_finalize(std::exchange(ctx_, nullptr));
      throw;
    }
  }
  ~Context() {
    if (!ctx_) return;
    if (std::this_thread::get_id() != owner_) {
      // Its GL context is current in the thread that made it: finalizing here would fail
      // there. Left as it is (its frames in flight are lost), and said.
      PyErr_WarnEx(PyExc_RuntimeWarning,
                   "an osao.Context was freed in another thread than the one that made it and "
                   "could not be closed; close() it in its own thread",
                   1);
      PyErr_Clear();  // a destructor cannot raise
      return;
    }
    osao_finalize(std::exchange(ctx_, nullptr));
  }

  // True if the step was rendered: not a step the deck skips, nor a frame dropped under `on_error
  // warn` (then osao_execute returns OSAO_OK and the report says so).
  // `values`: the labels' {v_NAME} values from this frame on.
  // `bonds`: between p's particles, or null.
  bool execute(long long step, double time, const Particles& p, const Bonds* bonds,
               const osao_box* box, const std::vector<std::pair<std::string, double>>& values) {
    osao_status s = OSAO_OK;
    bool dropped = false;
    if (bonds) bonds->check(p.count());
    locked("execute", [&](osao_context* c) {
      for (const auto& [name, value] : values)
        if (s == OSAO_OK) s = osao_set_value(c, name.c_str(), value);
      if (s == OSAO_OK) s = osao_set_opacity(c, p.opacity(), p.opacity_stride());
      if (s == OSAO_OK)
        s = osao_execute_bonded(c, step, time, &p.c(), bonds ? &bonds->c() : nullptr, box);
      osao_frame_report r{};
      if (s == OSAO_OK && osao_last_report(c, &r) == OSAO_OK)
        dropped = r.step == step && r.dropped != 0;
    });
    deliver(s);
    return s == OSAO_OK && !dropped;
  }

  void flush() {
    osao_status s = OSAO_OK;
    locked("flush", [&](osao_context* c) { s = osao_flush(c); });
    deliver(s);
  }

  // Writes the frames in flight and frees the context; a second close does nothing.
  void close() {
    osao_status s = OSAO_OK;
    bool was_open = false;
    if (!ctx_) return;  // also at exit, when osao closed it in its thread
    if (std::this_thread::get_id() != owner_)
      argument_error(
          "osao.Context.close: called from another thread than the one that made "
          "this Context, whose OpenGL context is current there");
    without_gil([&] {
      std::lock_guard<std::mutex> one_call(call_);
      if (!ctx_) return;
      was_open = true;
      // The frames in flight written first, so that last_frame stays readable after close.
      const osao_status flushed = osao_flush(ctx_);
      last_frame_ = osao_last_frame(ctx_);
      s = osao_finalize(std::exchange(ctx_, nullptr));
      if (s == OSAO_OK && flushed != OSAO_OK && flushed != OSAO_SKIPPED) s = flushed;
    });
    if (!was_open) return;
    if (s != OSAO_OK && s != OSAO_SKIPPED) {
      // The context is gone: its message came through the callback.
      std::string why = "osao_finalize failed";
      for (auto& [status, message] : pending_)
        if (status != OSAO_OK) why = message;
      pending_.clear();
      raise(s, why);
    }
    deliver(OSAO_OK);
  }

  bool closed() const { return ctx_ == nullptr; }
  std::thread::id owner() const { return owner_; }
  // At exit, in its own thread without the GIL (close_contexts_of_this_thread): the frames in
  // flight written, the stream and movie closed; what it says goes to osao's own log only.
  void close_at_exit() {
    std::lock_guard<std::mutex> one_call(call_);
    if (!ctx_) return;
    osao_flush(ctx_);
    last_frame_ = osao_last_frame(ctx_);
    osao_finalize(std::exchange(ctx_, nullptr));
  }
  void set_log(py::object handler) { log_handler_ = std::move(handler); }

  // The garbage collector sees the handler (tp_traverse) and may drop it to break a cycle
  // (tp_clear, after the finalizers: a Context closed by its __del__ still says its last
  // lines). on_log=self.method of the object holding the Context is such a cycle: hidden in
  // the C++ object, it kept the stream open for the process's life.
  int traverse(visitproc visit, void* arg) const {
    Py_VISIT(log_handler_.ptr());
    return 0;
  }
  void clear() { log_handler_ = py::none(); }

  // After close: the last frame the stream wrote.
  py::str last_frame() {
    if (!ctx_) return text(last_frame_);
    std::string file;
    locked("last_frame", [&](osao_context* c) { file = osao_last_frame(c); });
    return text(file);
  }
  bool draws_bonds() const { return draws_bonds_; }
  // A line of the bridges' own (the type-element map) for the log handler, as osao's lines.
  void say(const std::string& line) {
    {
      std::lock_guard<std::mutex> lock(said_);
      lines_.push_back(line);
    }
    deliver(OSAO_OK);
  }

  // The settings as the whole deck left them (osao_query.h), typed.
  py::str output() { return text(string_of("output", osao_setting_output)); }
  py::str log() { return text(string_of("log", osao_setting_log)); }
  py::str color_by() { return text(string_of("color_by", osao_setting_color_by)); }
  py::str notes() { return text(string_of("notes", osao_setting_notes)); }
  int64_t every() {
    int64_t every = 0;
    locked("every", [&](osao_context* c) { every = osao_setting_every(c); });
    return every;
  }
  py::tuple view() {
    double theta = 0, phi = 0;
    locked("view", [&](osao_context* c) { osao_setting_view(c, &theta, &phi); });
    return py::make_tuple(theta, phi);
  }
  bool ao_periodic() {
    int yes = 0;
    locked("ao_periodic", [&](osao_context* c) { yes = osao_setting_ao_periodic(c); });
    return yes != 0;
  }
  double type_radius(int type) {
    double radius = 0;
    locked("type_radius", [&](osao_context* c) { radius = osao_setting_type_radius(c, type); });
    return radius;
  }
  py::tuple highest_type() {
    int type = 0;
    std::string where;
    locked("highest_type", [&](osao_context* c) {
      const char* w = "";
      type = osao_setting_highest_type(c, &w);
      where = w;
    });
    return py::make_tuple(type, text(where));
  }

  py::dict last_report() {
    osao_frame_report r{};
    std::string file;
    locked("last_report", [&](osao_context* c) {
      osao_last_report(c, &r);
      file = r.file ? r.file : "";
    });
    py::dict d;
    d["step"] = r.step, d["status"] = static_cast<int>(r.status), d["dropped"] = r.dropped != 0;
    d["particles"] = r.particles, d["file"] = text(file), d["frames"] = r.frames;
    d["failures"] = r.failures, d["seconds"] = r.seconds;
    return d;
  }

 private:
  std::string string_of(const char* what, const char* (*get)(const osao_context*)) {
    std::string value;
    locked(what, [&](osao_context* c) { value = get(c); });
    return value;
  }

  // Runs f(context) one call at a time, without the GIL (released before taking the lock, so
  // that a thread waiting for the lock never holds the GIL the running call needs at its end).
  template <class F>
  void locked(const char* what, F&& f) {
    if (std::this_thread::get_id() != owner_)
      argument_error(std::string("osao.Context.") + what +
                     ": called from another thread than the one that made this Context, whose "
                     "OpenGL context is current there; make the Context in the thread that draws");
    bool open = false;
    without_gil([&] {
      std::lock_guard<std::mutex> one_call(call_);
      if (ctx_) open = true, f(ctx_);
    });
    if (!open) argument_error(std::string("osao.Context.") + what + ": this context is closed");
  }

  // Hands what osao reported during the call to Python: raises for a failed status, else
  // warns for each error and warning that the run went on after.
  void deliver(osao_status s) {
    std::vector<std::pair<osao_status, std::string>> said;
    std::vector<std::string> lines;
    {
      std::lock_guard<std::mutex> lock(said_);
      said.swap(pending_);
      lines.swap(lines_);
    }
    // A log handler that raises does not replace the call's own outcome: its error comes last.
    std::optional<py::error_already_set> handler_failed;
    for (const std::string& line : lines) {
      if (log_handler_.is_none() || handler_failed) break;
      try {
        log_handler_(text(line));
      } catch (py::error_already_set& e) {
        handler_failed = std::move(e);
      }
    }
    if (s != OSAO_OK && s != OSAO_SKIPPED)
      raise(s, python_words(ctx_ ? osao_last_error(ctx_) : "osao failed"));
    for (auto& [status, message] : said)
      if (PyErr_WarnEx(exceptions.frame_warning, printable(python_words(message)).c_str(), 2) < 0)
        throw py::error_already_set();  // warnings turned into errors
    if (handler_failed) throw std::move(*handler_failed);
  }

  static void on_error(osao_status status, const char* message, void* self) {
    auto* c = static_cast<Context*>(self);
    std::lock_guard<std::mutex> lock(c->said_);
    c->pending_.emplace_back(status, message ? message : "");
  }
  static void on_log(const char* line, void* self) {
    auto* c = static_cast<Context*>(self);
    std::lock_guard<std::mutex> lock(c->said_);
    c->lines_.emplace_back(line ? line : "");
  }

  osao_context* ctx_ = nullptr;
  std::string last_frame_;                              // osao_last_frame as the context was closed
  bool draws_bonds_ = false;                            // osao_setting_bonds, asked as it opened
  std::thread::id owner_ = std::this_thread::get_id();  // where the GL context is current
  std::mutex call_;  // one osao call at a time per context, whichever Python thread makes it
  std::mutex said_;  // the callbacks may come from osao's writer thread
  std::vector<std::pair<osao_status, std::string>> pending_;
  std::vector<std::string> lines_;
  py::object log_handler_ = py::none();

  // In exit_state().contexts while it lives (also when the constructor fails after it).
  struct Listed {
    explicit Listed(Context* c) : c_(c) {
      Exit& e = exit_state();
      std::lock_guard<std::mutex> lock(e.contexts_mutex);
      e.contexts.push_back(c_);
    }
    ~Listed() {
      Exit& e = exit_state();
      std::lock_guard<std::mutex> lock(e.contexts_mutex);
      // Not there in a forked child for the parent's contexts (exit_state_after_fork).
      const auto at = std::find(e.contexts.begin(), e.contexts.end(), c_);
      if (at != e.contexts.end()) e.contexts.erase(at);
    }
    Listed(const Listed&) = delete;
    Listed& operator=(const Listed&) = delete;
    Context* c_;
  };
  Listed listed_{this};
};

void close_contexts_of_this_thread() {
  Exit& e = exit_state();
  std::lock_guard<std::mutex> lock(e.contexts_mutex);
  for (Context* c : e.contexts)
    if (c->owner() == std::this_thread::get_id()) c->close_at_exit();
}

// Whether a Context made in another thread than this one is open; with the GIL and no thread
// inside an osao call (busy 0), when no thread writes their ctx_.
bool open_elsewhere() {
  Exit& e = exit_state();
  std::lock_guard<std::mutex> lock(e.contexts_mutex);
  for (const Context* c : e.contexts)
    if (!c->closed() && c->owner() != std::this_thread::get_id()) return true;
  return false;
}

// The exit handler's end: waits, without the GIL, until no other thread is inside an osao call
// and, for at most `grace` seconds, until the contexts of other threads are closed (a thread
// between two calls comes to its next one and closes them there), all within `limit` seconds.
// Then a call that still ends stays where it is; one made later closes its thread's contexts
// holding the GIL. False if the limit was reached.
bool exit_waits(double limit, double grace) {
  Exit& e = exit_state();
  using clock = std::chrono::steady_clock;
  const auto start = clock::now();
  const auto seconds = [](double s) {
    return std::chrono::duration_cast<clock::duration>(std::chrono::duration<double>(s));
  };
  for (;;) {
    {
      std::lock_guard<std::mutex> lock(e.mutex);
      const auto waited = clock::now() - start;
      const bool quiet = e.busy == 0 && (waited >= seconds(grace) || !open_elsewhere());
      if (quiet || waited >= seconds(limit)) {
        e.phase = Exit::closed;
        if (!quiet)
          PySys_WriteStderr(
              "osao: at exit, %d thread(s) still inside an osao call after %.0f s; the "
              "process ends without waiting for them\n",
              e.busy, limit);
        return quiet;
      }
    }
    PyThreadState* state = PyEval_SaveThread();
    {
      std::unique_lock<std::mutex> lock(e.mutex);
      e.changed.wait_for(lock, std::chrono::milliseconds(10));
    }
    PyEval_RestoreThread(state);
  }
}

// The Context of a _Context object for the garbage collector; nullptr for one not (or no
// longer) constructed, which has no handler to show. Read from the instance as it is, not
// through py::cast: for an object whose constructor has not returned (another thread inside
// osao_initialize, which runs without the GIL) the cast allocates an uninitialised Context in
// its place and returns it, whose handler the collector then visited: a crash of any collection
// made meanwhile, such as the interpreter's last one at exit with a daemon thread there.
Context* context_of(PyObject* self) {
  auto* inst = reinterpret_cast<py::detail::instance*>(self);
  // One C++ type and a unique_ptr holder: pybind11's simple layout (false while the object's
  // memory is still zero, before pybind11 has laid it out).
  if (!inst->simple_layout || !inst->simple_holder_constructed) return nullptr;
  return static_cast<Context*>(inst->simple_value_holder[0]);
}

}  // namespace

PYBIND11_MODULE(_osao, m) {
  m.doc() = "osao's C API for Python (use the package osao, not this module)";
  make_exceptions(m);

  py::class_<osao_box>(m, "Box", "The simulation box (see osao.Box)")
      .def(py::init(&make_box), py::arg("lo"), py::arg("hi"), py::arg("periodic"), py::arg("tilt"))
      .def_property_readonly("lo",
                             [](const osao_box& b) { return std::vector<double>(b.lo, b.lo + 3); })
      .def_property_readonly("hi",
                             [](const osao_box& b) { return std::vector<double>(b.hi, b.hi + 3); })
      .def_property_readonly(
          "periodic",
          [](const osao_box& b) {
            return std::vector<bool>{b.periodic[0] != 0, b.periodic[1] != 0, b.periodic[2] != 0};
          })
      .def_property_readonly(
          "tilt", [](const osao_box& b) { return std::vector<double>(b.tilt, b.tilt + 3); });

  py::class_<Particles>(m, "Particles",
                        "One frame's particles, described in place (see osao.Particles)")
      .def(py::init<py::object, py::object, py::object, py::object, py::object, py::object>(),
           py::arg("positions"), py::arg("types") = py::none(), py::arg("radii") = py::none(),
           py::arg("scalar") = py::none(), py::arg("mask") = py::none(),
           py::arg("opacity") = py::none())
      .def_property_readonly("count", &Particles::count)
      .def_property_readonly("dtype", &Particles::dtype)
      .def_property_readonly("copies", &Particles::copies,
                             "the arrays converted to a copy (empty: osao reads yours)")
      .def_property_readonly("addresses", &Particles::addresses,
                             "where osao reads each array (x, y, z, types, ...)")
      .def("__len__", &Particles::count);

  py::class_<Bonds>(m, "Bonds", "One frame's bonds, described in place (see osao.Bonds)")
      .def(py::init<py::object, py::object>(), py::arg("bonds"), py::arg("types") = py::none())
      .def_property_readonly("copied", &Bonds::copied,
                             "whether the arrays were converted to a copy")
      .def("__len__", &Bonds::count);

  py::class_<Context>(m, "_Context", py::custom_type_setup([](PyHeapTypeObject* heap_type) {
                        PyTypeObject* type = &heap_type->ht_type;
                        type->tp_flags |= Py_TPFLAGS_HAVE_GC;
                        type->tp_traverse = [](PyObject* self, visitproc visit, void* arg) {
                          Py_VISIT(Py_TYPE(self));  // a heap type's instances hold their type
                          Context* c = context_of(self);
                          return c ? c->traverse(visit, arg) : 0;
                        };
                        type->tp_clear = [](PyObject* self) {
                          if (Context* c = context_of(self)) c->clear();
                          return 0;
                        };
                      }))
      .def(py::init<py::object, py::object, int>(), py::arg("deck_file"), py::arg("deck_text"),
           py::arg("fortran_comm"))
      .def(
          "execute",
          [](Context& c, long long step, double time, const Particles& p, const py::object& box,
             const std::vector<std::pair<std::string, double>>& values, const py::object& bonds) {
            const Bonds* b = bonds.is_none() ? nullptr : &bonds.cast<const Bonds&>();
            if (box.is_none()) return c.execute(step, time, p, b, nullptr, values);
            const osao_box x = box.cast<osao_box>();
            return c.execute(step, time, p, b, &x, values);
          },
          py::arg("step"), py::arg("time"), py::arg("particles"), py::arg("box"), py::arg("values"),
          py::arg("bonds") = py::none())
      .def("draws_bonds", &Context::draws_bonds)
      .def("say", &Context::say)
      .def("flush", &Context::flush)
      .def("close", &Context::close)
      .def_property_readonly("closed", &Context::closed)
      .def("set_log", &Context::set_log)
      .def("last_frame", &Context::last_frame)
      .def("output", &Context::output)
      .def("log", &Context::log)
      .def("color_by", &Context::color_by)
      .def("notes", &Context::notes)
      .def("every", &Context::every)
      .def("view", &Context::view)
      .def("ao_periodic", &Context::ao_periodic)
      .def("type_radius", &Context::type_radius)
      .def("highest_type", &Context::highest_type)
      .def("last_report", &Context::last_report);

  m.def(
      "element_symbols", [] { return osao::element_symbols(); },
      "The element symbols the deck's `element` knows (C, Fe, ...), in the table's order.");

  m.def(
      "_exit_begins",
      [] {
        Exit& e = exit_state();
        std::lock_guard<std::mutex> lock(e.mutex);
        e.phase = Exit::closing;
        e.by = std::this_thread::get_id();
      },
      "At exit (osao._at_exit): another thread's osao call from now on closes that thread's "
      "contexts and raises SystemExit there.");
  m.def("_exit_waits", &exit_waits, py::arg("limit"), py::arg("grace"),
        "At exit, after _exit_begins: waits for the other threads' osao calls to end.");

  m.attr("NO_MPI") = OSAO_NO_MPI;
  pthread_atfork(nullptr, nullptr, exit_state_after_fork);
}
