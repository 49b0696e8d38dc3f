// rotkit::legoland::join_segments (segment_joining.hpp) on rendered edges:
// a broken line becomes one line, two parallel edges stay two, and the
// pieces of an arc are told apart as a curve.

#include "support/catch.hpp"

#include <rotkit/constants.hpp>
#include <rotkit/errors.hpp>
#include <rotkit/legoland/opencv.hpp>
#include <rotkit/legoland/segment_joining.hpp>

#include <opencv2/imgproc.hpp>

#include <cmath>
#include <random>
#include <vector>

using namespace rotkit::legoland;

namespace {

/// A grey picture with a little noise, blurred like a camera's (σ 1 px).
cv::Mat finish(cv::Mat image, std::uint64_t seed) {
  cv::theRNG().state = seed;
  cv::Mat noise(image.size(), CV_32F);
  cv::randn(noise, 0, 2);
  cv::Mat f;
  image.convertTo(f, CV_32F);
  cv::GaussianBlur(f, f, cv::Size(0, 0), 1.0);
  f += noise;
  cv::Mat out;
  f.convertTo(out, CV_8U);
  return out;
}

/// A bright region below the rows 60/61 from x = 10 to 150, the edge
/// broken at x = 79–80 where the lower side is dark too (a shadow across it).
cv::Mat broken_edge() {
  cv::Mat image(120, 160, CV_8UC1, cv::Scalar(60));
  cv::rectangle(image, cv::Point(10, 61), cv::Point(150, 110), cv::Scalar(180), cv::FILLED);
  cv::rectangle(image, cv::Point(79, 61), cv::Point(80, 110), cv::Scalar(60), cv::FILLED);
  return finish(image, 1);
}

/// The pieces refitted on `image`, as join_segments takes them.
std::vector<EdgePiece> refitted(const cv::Mat& image, const std::vector<Segment>& detected,
                                rotkit::legoland::detail::GradientField& field) {
  field = rotkit::legoland::detail::gradient_field(image, 1.0);
  std::vector<EdgePiece> pieces;
  for (const Segment& s : detected) {
    const LineFit fit = refit_segment(field.view(), s, RefitOptions());
    REQUIRE(fit.segment);
    pieces.push_back(EdgePiece::of(fit));
  }
  return pieces;
}

}  // namespace

TEST_CASE("the pieces of a broken edge are joined into one line over its whole extent", "[legoland][joining]") {
  // broken_edge: the pieces on either side of the shadow
  const cv::Mat image = broken_edge();
  rotkit::legoland::detail::GradientField field;
  const std::vector<EdgePiece> pieces =
      refitted(image, {Segment{Eigen::Vector2d(14, 60.0), Eigen::Vector2d(75, 60.2)},
                       Segment{Eigen::Vector2d(84, 61.0), Eigen::Vector2d(146, 60.7)}},
               field);
  const JoinedSegments joined = join_segments(field.view(), pieces, RefitOptions(), JoinOptions());
  REQUIRE(joined.segments.size() == 1);
  CHECK(joined.lines_joined == 1);
  CHECK(joined.pieces_joined == 2);
  const Segment& line = joined.segments[0];
  REQUIRE(line.covariance);
  CHECK(line.length() > 125);
  // on the edge (between the rows 60 and 61: y = 60.5) at both ends
  CHECK_THAT(line.start.y(), Catch::Matchers::WithinAbs(60.5, 0.15));
  CHECK_THAT(line.end.y(), Catch::Matchers::WithinAbs(60.5, 0.15));
  // one line is more precise than either piece: its angle's variance is smaller
  auto angle_variance = [](const Segment& s) {
    const Eigen::Matrix2d& c = *s.covariance;
    return (c(0, 0) + c(1, 1) - 2 * c(0, 1)) / (s.length() * s.length());
  };
  CHECK(angle_variance(line) < angle_variance(pieces[0].segment));
  CHECK(angle_variance(line) < angle_variance(pieces[1].segment));
}

TEST_CASE("pieces shorter than min_piece_length take no part in joining and are passed through", "[legoland][joining]") {
  // broken_edge, its right piece detected 12 px long
  const cv::Mat image = broken_edge();
  rotkit::legoland::detail::GradientField field;
  const std::vector<EdgePiece> pieces =
      refitted(image, {Segment{Eigen::Vector2d(14, 60.0), Eigen::Vector2d(75, 60.2)},
                       Segment{Eigen::Vector2d(84, 61.0), Eigen::Vector2d(96, 60.9)}},
               field);
  const double short_length = pieces[1].segment.length();
  REQUIRE(short_length < 30);
  JoinOptions taking, leaving;
  taking.min_piece_length = short_length - 1;
  leaving.min_piece_length = short_length + 1;
  const JoinedSegments joined = join_segments(field.view(), pieces, RefitOptions(), taking);
  CHECK(joined.lines_joined == 1);
  REQUIRE(joined.segments.size() == 1);
  const JoinedSegments left = join_segments(field.view(), pieces, RefitOptions(), leaving);
  CHECK(left.lines_joined == 0);
  CHECK(left.pieces_joined == 0);
  REQUIRE(left.segments.size() == 2);
  CHECK(left.segments[1].start == pieces[1].segment.start);
  CHECK(left.segments[1].end == pieces[1].segment.end);
}

TEST_CASE("parallel edges, edges of opposite polarity and distant pieces are not joined", "[legoland][joining]") {
  // A bright bar from y = 50 to 57: its two edges are 7 px apart and of
  // opposite polarity; and a second bar further along, 3 px lower.
  cv::Mat image(120, 200, CV_8UC1, cv::Scalar(60));
  cv::rectangle(image, cv::Point(10, 50), cv::Point(90, 57), cv::Scalar(180), cv::FILLED);
  cv::rectangle(image, cv::Point(94, 53), cv::Point(190, 60), cv::Scalar(180), cv::FILLED);
  image = finish(image, 2);
  rotkit::legoland::detail::GradientField field;
  const std::vector<EdgePiece> pieces =
      refitted(image, {Segment{Eigen::Vector2d(14, 49.5), Eigen::Vector2d(86, 49.5)},
                       Segment{Eigen::Vector2d(86, 57.5), Eigen::Vector2d(14, 57.5)},
                       Segment{Eigen::Vector2d(98, 52.5), Eigen::Vector2d(186, 52.5)}},
               field);
  const JoinedSegments joined = join_segments(field.view(), pieces, RefitOptions(), JoinOptions());
  CHECK(joined.lines_joined == 0);
  CHECK(joined.segments.size() == 3);
}

TEST_CASE("a jog of one pixel fails the endpoint test, and one line through it fails the F test",
          "[legoland][joining]") {
  // broken_edge, its right part one row lower: the pieces pass the cheap
  // gates (same polarity and direction, an 8 px gap), so what keeps them
  // apart is the statistics. Each test is checked on its own: the endpoint
  // χ² on the pair, the F test on one line forced through both; on the
  // straight edge both accept.
  cv::Mat image(120, 160, CV_8UC1, cv::Scalar(60));
  cv::rectangle(image, cv::Point(10, 61), cv::Point(78, 110), cv::Scalar(180), cv::FILLED);
  cv::rectangle(image, cv::Point(81, 62), cv::Point(150, 110), cv::Scalar(180), cv::FILLED);
  image = finish(image, 3);
  const Segment left{Eigen::Vector2d(14, 60.5), Eigen::Vector2d(74, 60.5)};
  const Segment right{Eigen::Vector2d(85, 61.5), Eigen::Vector2d(146, 61.5)};
  rotkit::legoland::detail::GradientField field;
  const std::vector<EdgePiece> jogged = refitted(image, {left, right}, field);
  REQUIRE(std::abs(jogged[0].segment.start.y() - jogged[1].segment.start.y()) > 0.8);
  const JoinOptions options;
  const detail::PieceSet set(jogged);
  const double chi2_2 = detail::chi2_quantile(2, detail::kNormalQuantile99);
  CHECK(set.frames[0].gradient_normal.dot(set.frames[1].gradient_normal) > std::cos(options.max_angle_deg * rotkit::kDegree));
  CHECK_FALSE(detail::on_one_line(jogged[0], set.frames[0], jogged[1], options.max_gap, chi2_2));
  CHECK(detail::collinear_groups(set, options).size() == 2);
  CHECK_FALSE(detail::joined_segment(field.view(), set, {0, 1}, RefitOptions()));
  CHECK(join_segments(field.view(), jogged, RefitOptions(), options).lines_joined == 0);

  rotkit::legoland::detail::GradientField straight_field;
  const std::vector<EdgePiece> straight =
      refitted(broken_edge(), {Segment{Eigen::Vector2d(14, 60.0), Eigen::Vector2d(75, 60.2)},
                               Segment{Eigen::Vector2d(84, 61.0), Eigen::Vector2d(146, 60.7)}},
               straight_field);
  const detail::PieceSet straight_set(straight);
  CHECK(detail::on_one_line(straight[0], straight_set.frames[0], straight[1], options.max_gap, chi2_2));
  CHECK(detail::joined_segment(straight_field.view(), straight_set, {0, 1}, RefitOptions()));
}

TEST_CASE("the pieces of an arc are a curve and are dropped, a straight chain is not", "[legoland][joining]") {
  // A bright disc of radius 150 px centred below the picture: its rim is an
  // arc, which a detector returns as a chain of nearly straight chords.
  cv::Mat image(200, 320, CV_8UC1, cv::Scalar(60));
  const Eigen::Vector2d centre(160, 200);
  const double radius = 150;
  cv::circle(image, cv::Point(160, 200), 150, cv::Scalar(180), cv::FILLED, cv::LINE_AA);
  image = finish(image, 3);
  std::vector<Segment> chords;
  for (int k = -3; k < 3; ++k) {
    const double a0 = -rotkit::kPi / 2 + 0.17 * k, a1 = a0 + 0.17;
    chords.push_back(Segment{centre + radius * Eigen::Vector2d(std::cos(a0), std::sin(a0)),
                             centre + radius * Eigen::Vector2d(std::cos(a1), std::sin(a1))});
  }
  rotkit::legoland::detail::GradientField field;
  const std::vector<EdgePiece> arc = refitted(image, chords, field);
  const JoinedSegments curve = join_segments(field.view(), arc, RefitOptions(), JoinOptions());
  CHECK(curve.lines_joined == 0);
  CHECK(curve.curve_pieces == 6);
  CHECK(curve.segments.empty());
  JoinOptions keep;
  keep.drop_curves = false;
  CHECK(join_segments(field.view(), arc, RefitOptions(), keep).segments.size() == 6);

  // Three pieces of a straight edge, each overlapping the next, joined into
  // one line and not taken for a curve.
  cv::Mat straight(120, 200, CV_8UC1, cv::Scalar(60));
  cv::rectangle(straight, cv::Point(10, 61), cv::Point(190, 110), cv::Scalar(180), cv::FILLED);
  straight = finish(straight, 4);
  const std::vector<EdgePiece> line =
      refitted(straight, {Segment{Eigen::Vector2d(14, 60.5), Eigen::Vector2d(70, 60.5)},
                          Segment{Eigen::Vector2d(72, 60.5), Eigen::Vector2d(128, 60.5)},
                          Segment{Eigen::Vector2d(130, 60.5), Eigen::Vector2d(186, 60.5)}},
               field);
  const JoinedSegments joined = join_segments(field.view(), line, RefitOptions(), JoinOptions());
  CHECK(joined.curve_pieces == 0);
  CHECK(joined.lines_joined == 1);
  REQUIRE(joined.segments.size() == 1);
  CHECK(joined.segments[0].length() > 170);
}

TEST_CASE("join options out of range are rejected", "[legoland][joining]") {
  const std::vector<float> zeros(16, 0.0f);
  const GradientView<float> view{zeros.data(), zeros.data(), 4, 4, 4, 1.0};
  JoinOptions bad;
  bad.max_gap = -1;
  CHECK_THROWS_WITH(join_segments(view, {}, RefitOptions(), bad), Catch::Contains("max_gap"));
  bad = JoinOptions();
  bad.min_curve_pieces = 2;
  CHECK_THROWS_WITH(join_segments(view, {}, RefitOptions(), bad), Catch::Contains("min_curve_pieces"));
  bad = JoinOptions();
  bad.max_turn_deg = 0;
  CHECK_THROWS_AS(join_segments(view, {}, RefitOptions(), bad), rotkit::invalid_input);
  CHECK(join_segments(view, {}, RefitOptions(), JoinOptions()).segments.empty());
}
