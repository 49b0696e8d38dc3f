// rotkit._core: the native module under the rotkit Python package.

#include "py_rotation.hpp"

NB_MODULE(_core, m) {
  m.doc() = "rotkit's native module; import rotkit instead.";
  rotkit_python::bind_rotation(m);
  rotkit_python::bind_estimators(m);
  rotkit_python::bind_legoland(m);
}
