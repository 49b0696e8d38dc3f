// FiniteGroup: orders, closure, smallest angles, binary groups, reduction to
// the central Voronoi cell (erratum 9) and the group distance.

#include <rotkit/constants.hpp>
#include <rotkit/groups.hpp>

#include <cmath>
#include <random>
#include <string>

#include "support/catch.hpp"
#include "support/matchers.hpp"
#include "support/reference.hpp"

using namespace rotkit_test;
using namespace rotkit_synthetic;

namespace {

using rotkit::kDegree;

struct GroupCase {
  std::string name;
  std::size_t order;
  double smallest_angle_deg;
  double cell_radius_deg;  // largest angle in the central Voronoi cell
};

template <typename S>
const rotkit::FiniteGroup<S>& group_named(const std::string& name) {
  if (name == "T") return rotkit::FiniteGroup<S>::tetrahedral();
  if (name == "O") return rotkit::FiniteGroup<S>::octahedral();
  return rotkit::FiniteGroup<S>::icosahedral();
}

const GroupCase kGroups[] = {{"T", 12, 120, 90}, {"O", 24, 90, 62.7994}, {"I", 60, 72, 44.4775}};

template <typename S>
double tol() {
  return 64 * double(std::numeric_limits<S>::epsilon());
}

}  // namespace

TEMPLATE_TEST_CASE("the groups have their orders, identity first, and are closed", "[groups]", double, float) {
  using S = TestType;
  for (const GroupCase& c : kGroups) {
    CAPTURE(c.name);
    const auto& g = group_named<S>(c.name);
    REQUIRE(g.order() == c.order);
    REQUIRE(g.elements().size() == c.order);
    REQUIRE(g.quaternions().size() == 2 * c.order);
    CHECK(g.elements().front().angle() == S(0));
    auto index_of = [&](const rotkit::Rotation<S>& r) {
      int found = -1, count = 0;
      for (std::size_t k = 0; k < g.order(); ++k) {
        if (double(g.elements()[k].angle_to(r)) < tol<S>()) {
          found = int(k);
          ++count;
        }
      }
      return count == 1 ? found : -1;
    };
    double smallest = 1e9;
    for (const auto& a : g.elements()) {
      CHECK(index_of(a.inverse()) >= 0);
      for (const auto& b : g.elements()) CHECK(index_of(a * b) >= 0);
      if (a.angle() > S(0)) smallest = std::min(smallest, double(a.angle()));
    }
    CHECK(std::abs(smallest - c.smallest_angle_deg * kDegree) < 1e3 * tol<S>());
  }
}

TEMPLATE_TEST_CASE("quaternions() is the binary group: closed, both signs, unit", "[groups]", double, float) {
  using S = TestType;
  for (const GroupCase& c : kGroups) {
    CAPTURE(c.name);
    const auto& qs = group_named<S>(c.name).quaternions();
    auto contains = [&](const Eigen::Quaternion<S>& q) {
      int count = 0;
      for (const auto& p : qs) count += (p.coeffs() - q.coeffs()).norm() < S(tol<S>()) ? 1 : 0;
      return count == 1;
    };
    for (const auto& p : qs) {
      CHECK(std::abs(double(p.norm()) - 1) < tol<S>());
      CHECK(contains(Eigen::Quaternion<S>(-p.w(), -p.x(), -p.y(), -p.z())));
      for (const auto& q : qs) CHECK(contains(p * q));
    }
  }
}

TEMPLATE_TEST_CASE("reduce lands in the central cell, never increases the angle, and is idempotent", "[groups]",
                   double, float) {
  using S = TestType;
  const std::uint64_t seed = 31;
  CAPTURE(seed);
  std::mt19937_64 rng(seed);
  for (const GroupCase& c : kGroups) {
    CAPTURE(c.name);
    const auto& g = group_named<S>(c.name);
    double largest = 0;
    for (int n = 0; n < 20000; ++n) {
      const auto r = random_rotation<S>(rng);
      const auto red = g.reduce(r);
      REQUIRE(red.element < g.order());
      CHECK_THAT(red.rotation, IsRotationNear(r * g.elements()[red.element], tol<S>()));
      CHECK(red.rotation.angle() <= r.angle() + S(tol<S>()));
      // no member of R G is closer to the identity
      for (const auto& e : g.elements()) CHECK(red.rotation.angle() <= (r * e).angle() + S(tol<S>()));
      const auto again = g.reduce(red.rotation);
      CHECK(again.rotation.angle_to(red.rotation) <= S(tol<S>()));
      CHECK(double(red.rotation.angle()) <= c.cell_radius_deg * kDegree + 1e-4);
      largest = std::max(largest, double(red.rotation.angle()));
    }
    // 20000 samples come within a few degrees of the cell's farthest corner.
    CHECK(largest >= (c.cell_radius_deg - 6) * kDegree);
  }
}

TEST_CASE("the octahedral cell in Cayley coordinates is the truncated cube (erratum 9)", "[groups]") {
  const auto& o = rotkit::FiniteGroup<double>::octahedral();
  const double edge = std::sqrt(2.0) - 1;
  std::mt19937_64 rng(8);
  double max_coord = 0, max_l1 = 0;
  for (int n = 0; n < 50000; ++n) {
    const Eigen::Vector3d u = o.reduce(random_rotation<double>(rng)).rotation.as_cayley();
    max_coord = std::max(max_coord, u.cwiseAbs().maxCoeff());
    max_l1 = std::max(max_l1, u.cwiseAbs().sum());
  }
  CHECK(max_coord <= edge + 1e-12);
  CHECK(max_l1 <= 1 + 1e-12);
  CHECK(max_coord >= edge - 0.02);  // the faces are reached
  CHECK(max_l1 >= 1 - 0.03);
  // The cell's corner (√2−1, √2−1, 3−2√2) is at 62.7994°, the cell radius.
  const Eigen::Vector3d corner(edge, edge, 3 - 2 * std::sqrt(2.0));
  const auto r = rotkit::Rotationd::from_cayley(corner);
  CHECK(std::abs(r.angle() / kDegree - 62.7994) < 1e-4);
  CHECK_THAT(o.reduce(r).rotation.angle(), Catch::Matchers::WithinAbs(r.angle(), 1e-12));
}

TEST_CASE("a quarter turn about an axis is a corner of the tetrahedral cell (90 degrees)", "[groups]") {
  // q = (cos 45°, sin 45°, 0, 0) is equally far from 1, i and (1+i+j+k)/2.
  const auto r = rotkit::Rotationd::from_axis_angle(Eigen::Vector3d::UnitX(), 90 * kDegree);
  CHECK_THAT(rotkit::FiniteGroup<double>::tetrahedral().reduce(r).rotation.angle(),
             Catch::Matchers::WithinAbs(90 * kDegree, 1e-12));
}

TEMPLATE_TEST_CASE("distance ignores the group and is a metric on the classes", "[groups]", double, float) {
  using S = TestType;
  std::mt19937_64 rng(12);
  const auto& o = rotkit::FiniteGroup<S>::octahedral();
  for (int n = 0; n < 2000; ++n) {
    const auto a = random_rotation<S>(rng), b = random_rotation<S>(rng), c = random_rotation<S>(rng);
    const auto& g = o.elements()[std::size_t(n) % o.order()];
    CHECK(double(o.distance(a, a * g)) <= tol<S>());
    CHECK(std::abs(double(o.distance(a, b) - o.distance(b, a))) <= tol<S>());
    CHECK(double(o.distance(a, c)) <= double(o.distance(a, b) + o.distance(b, c)) + tol<S>());
    CHECK_THAT(double(o.distance(a, b * g)), Catch::Matchers::WithinAbs(double(o.distance(a, b)), tol<S>()));
    CHECK(o.distance(a, b) <= a.angle_to(b) + S(tol<S>()));
  }
}
