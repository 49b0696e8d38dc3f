#pragma once
// rotkit — the finite rotation groups of the Platonic solids and their
// binary (quaternion) groups (Förstner 1999, sec. 2.3), with reduction to the
// central Voronoi cell.
//
//   group        rotations   unit quaternions (both signs)   smallest angle
//   tetrahedral  T, 12       binary tetrahedral, 24          120°
//   octahedral   O, 24       binary octahedral, 48            90°
//   icosahedral  I, 60       binary icosahedral, 120          72°
//
// A legoland camera rotation is defined only up to O acting on the right
// (R G): the numbering and the signs of the three scene axes are unknown.
// reduce(R) picks the member of R G closest to the identity, i.e. the one in
// the central Voronoi cell, whose largest angle is 90° (T), 62.7994° (O),
// 44.4775° (I). For O that cell is, in Cayley coordinates u = q/q0, the
// truncated cube |u_i| ≤ √2 − 1, |u1| + |u2| + |u3| ≤ 1 (docs/paper.md, erratum 9).

#include <Eigen/Core>

#include <cmath>
#include <cstddef>
#include <vector>

#include "rotkit/rotation.hpp"
#include "rotkit/tolerances.hpp"

namespace rotkit {

template <typename S>
class FiniteGroup {
 public:
  /// The member of R G closest to the identity, and the index g into
  /// elements() with rotation = R * elements()[g].
  struct Reduction {
    Rotation<S> rotation;
    std::size_t element;
  };

  /// T: the 12 rotations of the tetrahedron.
  static const FiniteGroup& tetrahedral() {
    static const FiniteGroup group(binary_tetrahedral_quaternions());
    return group;
  }
  /// O: the 24 rotations of the cube and the octahedron.
  static const FiniteGroup& octahedral() {
    static const FiniteGroup group(binary_octahedral_quaternions());
    return group;
  }
  /// I: the 60 rotations of the icosahedron and the dodecahedron.
  static const FiniteGroup& icosahedral() {
    static const FiniteGroup group(binary_icosahedral_quaternions());
    return group;
  }

  /// The rotations, identity first, each once (canonical quaternion sign).
  const std::vector<Rotation<S>>& elements() const { return elements_; }
  /// The binary group: every element's quaternion with both signs (2 × order).
  const std::vector<Quaternion<S>>& quaternions() const { return quaternions_; }
  std::size_t order() const { return elements_.size(); }

  /// The member of R G (G in the group) closest to the identity. The angle of
  /// q_R q_g is smallest where |w(q_R q_g)| = |q_R · conj(q_g)| is largest, so
  /// this is one small matrix product and an argmax. Ties (R on a cell
  /// boundary) go to the lowest index.
  Reduction reduce(const Rotation<S>& r) const {
    using std::abs;
    const Quaternion<S>& q = r.quaternion();
    const Vector4<S> qv(q.w(), q.x(), q.y(), q.z());
    const Eigen::Matrix<S, Eigen::Dynamic, 1> w = conjugates_ * qv;
    std::size_t best = 0;
    S best_w = abs(w(0));
    for (Eigen::Index g = 1; g < w.size(); ++g) {
      if (abs(w(g)) > best_w) {
        best_w = abs(w(g));
        best = static_cast<std::size_t>(g);
      }
    }
    return {r * elements_[best], best};
  }

  /// min over G of the angle of a⁻¹ b G: the angle between a and b when
  /// rotations that differ by a group element count as equal.
  S distance(const Rotation<S>& a, const Rotation<S>& b) const { return reduce(a.inverse() * b).rotation.angle(); }

 private:
  explicit FiniteGroup(const std::vector<Vector4<S>>& wxyz) {
    // One representative of each ±q pair, canonical sign, identity first.
    for (const Vector4<S>& v : wxyz) {
      const Rotation<S> r = Rotation<S>::from_wxyz(v);
      bool seen = false;
      for (const Rotation<S>& e : elements_) seen = seen || e.angle_to(r) < Tolerances<S>::same_group_element();
      if (!seen) elements_.push_back(r);
    }
    conjugates_.resize(static_cast<Eigen::Index>(elements_.size()), 4);
    for (std::size_t n = 0; n < elements_.size(); ++n) {
      const Quaternion<S> q = elements_[n].as_quaternion();
      conjugates_.row(static_cast<Eigen::Index>(n)) << q.w(), -q.x(), -q.y(), -q.z();
      quaternions_.push_back(q);
    }
    for (std::size_t n = 0; n < elements_.size(); ++n) {
      const Quaternion<S>& q = quaternions_[n];
      quaternions_.push_back(Quaternion<S>(-q.w(), -q.x(), -q.y(), -q.z()));
    }
  }

  /// All sign combinations of v over its non-zero entries.
  static void add_signed(std::vector<Vector4<S>>& out, const Vector4<S>& v) {
    for (int mask = 0; mask < 16; ++mask) {
      Vector4<S> s = v;
      bool redundant = false;
      for (int k = 0; k < 4; ++k) {
        if (mask & (1 << k)) {
          if (v(k) == S(0)) redundant = true;
          s(k) = -s(k);
        }
      }
      if (!redundant) out.push_back(s);
    }
  }

  // Binary tetrahedral group (24): ±1, ±i, ±j, ±k and (±1 ± i ± j ± k)/2.
  static std::vector<Vector4<S>> binary_tetrahedral_quaternions() {
    std::vector<Vector4<S>> q;
    q.push_back(Vector4<S>(1, 0, 0, 0));  // identity first
    for (int k = 0; k < 4; ++k) add_signed(q, Vector4<S>::Unit(k));
    add_signed(q, Vector4<S>::Constant(S(0.5)));
    return q;
  }

  // Binary octahedral group (48): the above and the 24 of (±1 ± i)/√2 type.
  static std::vector<Vector4<S>> binary_octahedral_quaternions() {
    std::vector<Vector4<S>> q = binary_tetrahedral_quaternions();
    using std::sqrt;
    const S h = S(1) / sqrt(S(2));
    for (int a = 0; a < 4; ++a) {
      for (int b = a + 1; b < 4; ++b) {
        Vector4<S> v = Vector4<S>::Zero();
        v(a) = h;
        v(b) = h;
        add_signed(q, v);
      }
    }
    return q;
  }

  // Binary icosahedral group (120): the binary tetrahedral group and the 96
  // even permutations of (0, ±1, ±1/φ, ±φ)/2, φ the golden ratio.
  static std::vector<Vector4<S>> binary_icosahedral_quaternions() {
    std::vector<Vector4<S>> q = binary_tetrahedral_quaternions();
    using std::sqrt;
    const S phi = (S(1) + sqrt(S(5))) / S(2);
    const S base[4] = {S(0), S(0.5), S(0.5) / phi, S(0.5) * phi};
    const int even[12][4] = {{0, 1, 2, 3}, {0, 2, 3, 1}, {0, 3, 1, 2}, {1, 0, 3, 2}, {1, 2, 0, 3}, {1, 3, 2, 0},
                             {2, 0, 1, 3}, {2, 1, 3, 0}, {2, 3, 0, 1}, {3, 0, 2, 1}, {3, 1, 0, 2}, {3, 2, 1, 0}};
    for (const auto& p : even) {
      add_signed(q, Vector4<S>(base[p[0]], base[p[1]], base[p[2]], base[p[3]]));
    }
    return q;
  }

  std::vector<Rotation<S>> elements_;
  std::vector<Quaternion<S>> quaternions_;
  Eigen::Matrix<S, Eigen::Dynamic, 4> conjugates_;  // rows (w, −x, −y, −z) of the elements
};

}  // namespace rotkit
