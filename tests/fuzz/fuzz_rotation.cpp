// Rotation<S>::from_* on arbitrary numbers (NaN, ±inf, subnormals, 1e308):
// a valid rotation or rotkit::invalid_input; and every as_* of a valid
// rotation is finite (as_rodrigues / as_cayley may refuse 180°).

#include "fuzz_common.hpp"

#include <rotkit/compose.hpp>
#include <rotkit/errors.hpp>

#include <array>
#include <string>

namespace {

template <typename S>
void check_outputs(const rotkit::Rotation<S>& r) {
  using rotkit_fuzz::require_finite;
  rotkit_fuzz::require_valid(r, "from_* returned an invalid rotation");
  require_finite(r.as_wxyz(), "as_wxyz");
  if (r.as_wxyz()(0) < 0) rotkit_fuzz::finding("quaternion not canonical (w < 0)");
  const auto aa = r.as_axis_angle();
  require_finite(aa.axis, "as_axis_angle axis");
  if (!(aa.angle >= 0 && aa.angle <= S(3.1415927))) rotkit_fuzz::finding("axis-angle angle outside [0, pi]");
  require_finite(r.as_rotation_vector(), "as_rotation_vector");
  require_finite(r.as_euler("ZYX"), "as_euler ZYX");
  require_finite(r.as_euler("xyx"), "as_euler xyx");
  for (auto f : {&rotkit::Rotation<S>::as_rodrigues, &rotkit::Rotation<S>::as_cayley}) {
    try {
      require_finite((r.*f)(), "as_rodrigues / as_cayley");
    } catch (const rotkit::invalid_input&) {
    }
  }
  rotkit_fuzz::require_valid(r * r.inverse(), "r * r.inverse()");
  rotkit_fuzz::require_valid(rotkit::Rotation<S>::from_rotation_vector(r.as_rotation_vector()), "rotvec round trip");
}

template <typename S>
void exercise(rotkit_fuzz::Bytes& in) {
  using R = rotkit::Rotation<S>;
  using V3 = rotkit::Vector3<S>;
  const auto v3 = [&] { return V3(in.numbers<3>().template cast<S>()); };
  static const std::array<const char*, 13> sequences = {"XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX", "XYX",
                                                        "zyz", "xyz", "zxz", "yxy", "ZYZ", "QQQ"};
  const std::uint8_t which = in.byte();
  try {
    switch (which % 8) {
      case 0: {
        rotkit::Matrix3<S> m;
        for (int k = 0; k < 9; ++k) m(k / 3, k % 3) = S(in.number());
        check_outputs(R::from_matrix(m));
        break;
      }
      case 1: {
        check_outputs(R::from_wxyz(in.numbers<4>().template cast<S>()));
        break;
      }
      case 2: {
        const V3 axis = v3();
        check_outputs(R::from_axis_angle(axis, S(in.number())));
        break;
      }
      case 3:
        check_outputs(R::from_rotation_vector(v3()));
        break;
      case 4:
        check_outputs(R::from_rodrigues(v3()));
        break;
      case 5:
        check_outputs(R::from_cayley(v3()));
        break;
      case 6: {
        const char* seq = sequences[in.byte() % sequences.size()];
        check_outputs(R::from_euler(seq, v3()));
        break;
      }
      case 7: {
        // composition of two rotations from rotation vectors, and the
        // paper's closed forms beside it
        const R a = R::from_rotation_vector(v3()), b = R::from_rotation_vector(v3());
        check_outputs(a * b);
        try {
          const V3 u = rotkit::compose_cayley(a.as_cayley(), b.as_cayley());
          rotkit_fuzz::require_finite(u, "compose_cayley");
          rotkit_fuzz::require_valid(R::from_cayley(u), "compose_cayley result");
        } catch (const rotkit::invalid_input&) {
        }
        break;
      }
    }
  } catch (const rotkit::invalid_input& e) {
    if (std::string(e.what()).empty()) rotkit_fuzz::finding("invalid_input without a message");
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  rotkit_fuzz::Bytes in(data, size);
  if (in.byte() & 1) {
    exercise<float>(in);
  } else {
    exercise<double>(in);
  }
  return 0;
}
