#include <rotkit/legoland/opencv.hpp>
#include <rotkit/legoland/opencv.hpp>  // and idempotent

#include "headers/alone.hpp"

ROTKIT_HEADER_ALONE("rotkit/legoland/opencv.hpp") {
  // a white square on black: LSD finds its four edges
  cv::Mat image(200, 200, CV_8UC1, cv::Scalar(0));
  cv::rectangle(image, cv::Point(50, 50), cv::Point(150, 150), cv::Scalar(255), cv::FILLED);
  const auto segments = rotkit::legoland::detect_segments(image);
  cv::Mat colour(200, 200, CV_8UC3, cv::Scalar(0, 0, 0));
  rotkit::legoland::draw_overlay(colour, segments, rotkit::legoland::ManhattanEstimate(),
                                 rotkit::legoland::InteriorOrientation{Eigen::Vector2d(100, 100), 200});
  return segments.size() >= 4 && cv::countNonZero(colour.reshape(1)) > 0;
}
