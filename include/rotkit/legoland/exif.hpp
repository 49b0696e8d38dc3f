#pragma once
// The camera of a photograph from its EXIF (libexif): make, model,
// orientation, and the focal length as a prior of the principal distance.
//
// The conversion to pixels, with the image as OpenCV reads it (OpenCV
// applies the EXIF orientation, so a portrait photograph stored sideways
// comes out upright):
// - FocalLengthIn35mmFilm f35 (mm) refers to the 43.27 mm diagonal of the
//   36 × 24 mm frame: c = f35 / 43.27 · √(w² + h²) pixels. The diagonal is
//   the same before and after the orientation, so this needs no care for it.
// - Else FocalLength f (mm) with FocalPlaneXResolution r (pixels per unit of
//   FocalPlaneResolutionUnit: 2 inch, 3 cm, 4 mm, 5 µm) measured on the
//   stored image of PixelXDimension columns: c = f · r / unit(mm) · (stored
//   columns now / PixelXDimension), the stored columns being the rows of the
//   image as read when the orientation turns it by 90° (5–8).
// A value outside 5–5000 mm (35 mm equivalent) or a principal distance
// outside 0.1–100 × the image diagonal is absurd: it is ignored, with a note.
// Nothing in the EXIF is trusted blindly and nothing in it can throw: a
// corrupt block gives no prior and a note.

#include <libexif/exif-data.h>

#include <cmath>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace rotkit::legoland::exif {

/// The 35 mm film diagonal, √(36² + 24²) mm, which FocalLengthIn35mmFilm refers to.
constexpr double kFilmDiagonalMm = 43.266615305567875;

/// The standard deviation of an EXIF focal length as a prior of c, relative:
/// the 35 mm equivalent is a whole number of millimetres (±1.4 % at 35 mm),
/// and the focal length is the lens' nominal one, which grows by a few per
/// cent as the lens focuses closer than infinity.
constexpr double kRelativeSigma = 0.05;

/// A prior of the principal distance and the camera it belongs to.
struct FocalPrior {
  double principal_distance = 0;  ///< pixels, for the image as read
  std::string tag;                ///< which EXIF tags gave it
};

struct Camera {
  std::string make, model;
  int orientation = 1;                  ///< EXIF 1–8 (1: as stored)
  std::optional<double> focal_35mm;     ///< FocalLengthIn35mmFilm, mm
  std::optional<double> focal_mm;       ///< FocalLength, mm
  std::optional<double> pixels_per_mm;  ///< FocalPlaneXResolution in pixels per mm
  std::optional<double> pixel_x_dimension;
  bool has_exif = false;
  std::vector<std::string> notes;       ///< what was ignored, and why

  /// "make model f mm": images with the same key share a camera and lens setting.
  std::string key() const {
    if (!has_exif || (make.empty() && model.empty())) return "";
    std::string k = make + " " + model;
    if (focal_mm) k += " " + std::to_string(*focal_mm) + " mm";
    if (focal_35mm) k += " (" + std::to_string(*focal_35mm) + " mm eq.)";
    return k;
  }
};

namespace detail {

struct ExifDataFree {
  void operator()(ExifData* d) const { exif_data_unref(d); }
};

inline ExifEntry* entry(ExifData* d, ExifIfd ifd, ExifTag tag) { return exif_content_get_entry(d->ifd[ifd], tag); }

/// The first component of a numeric entry, as a double; nothing for other formats.
inline std::optional<double> number(ExifData* d, ExifEntry* e) {
  if (!e || e->components < 1 || !e->data) return std::nullopt;
  const ExifByteOrder order = exif_data_get_byte_order(d);
  const unsigned size = exif_format_get_size(e->format);
  if (size == 0 || e->size < size) return std::nullopt;
  switch (e->format) {
    case EXIF_FORMAT_SHORT:
      return double(exif_get_short(e->data, order));
    case EXIF_FORMAT_LONG:
      return double(exif_get_long(e->data, order));
    case EXIF_FORMAT_RATIONAL: {
      const ExifRational r = exif_get_rational(e->data, order);
      if (r.denominator == 0) return std::nullopt;
      return double(r.numerator) / double(r.denominator);
    }
    case EXIF_FORMAT_SRATIONAL: {
      const ExifSRational r = exif_get_srational(e->data, order);
      if (r.denominator == 0) return std::nullopt;
      return double(r.numerator) / double(r.denominator);
    }
    default:
      return std::nullopt;
  }
}

inline std::string text(ExifEntry* e) {
  if (!e) return "";
  char buffer[256] = {0};
  exif_entry_get_value(e, buffer, sizeof buffer);
  std::string s(buffer);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\0')) s.pop_back();
  return s;
}

/// Millimetres per unit of FocalPlaneResolutionUnit.
inline std::optional<double> millimetres_per_unit(double unit) {
  if (unit == 2) return 25.4;
  if (unit == 3) return 10.0;
  if (unit == 4) return 1.0;
  if (unit == 5) return 1e-3;
  return std::nullopt;
}

}  // namespace detail

/// The EXIF of the file at path; has_exif false (with a note when a block
/// was there but unreadable) when there is none.
inline Camera read(const std::string& path) {
  Camera camera;
  std::unique_ptr<ExifData, detail::ExifDataFree> data(exif_data_new_from_file(path.c_str()));
  ExifData* d = data.get();
  if (!d) return camera;
  camera.has_exif = true;
  camera.make = detail::text(detail::entry(d, EXIF_IFD_0, EXIF_TAG_MAKE));
  camera.model = detail::text(detail::entry(d, EXIF_IFD_0, EXIF_TAG_MODEL));
  if (auto o = detail::number(d, detail::entry(d, EXIF_IFD_0, EXIF_TAG_ORIENTATION))) {
    if (*o >= 1 && *o <= 8) {
      camera.orientation = int(*o);
    } else {
      camera.notes.push_back("EXIF orientation " + std::to_string(*o) + " is not 1–8; ignored");
    }
  }
  auto in_range = [&](std::optional<double> v, const char* name, double lo, double hi) -> std::optional<double> {
    if (!v) return std::nullopt;
    if (std::isfinite(*v) && *v >= lo && *v <= hi) return v;
    std::string value = std::to_string(*v);
    camera.notes.push_back(std::string("EXIF ") + name + " " + value + " is absurd; ignored");
    return std::nullopt;
  };
  camera.focal_35mm = in_range(detail::number(d, detail::entry(d, EXIF_IFD_EXIF, EXIF_TAG_FOCAL_LENGTH_IN_35MM_FILM)),
                               "FocalLengthIn35mmFilm (mm)", 5, 5000);
  camera.focal_mm =
      in_range(detail::number(d, detail::entry(d, EXIF_IFD_EXIF, EXIF_TAG_FOCAL_LENGTH)), "FocalLength (mm)", 0.5, 5000);
  const auto resolution = detail::number(d, detail::entry(d, EXIF_IFD_EXIF, EXIF_TAG_FOCAL_PLANE_X_RESOLUTION));
  auto unit = detail::number(d, detail::entry(d, EXIF_IFD_EXIF, EXIF_TAG_FOCAL_PLANE_RESOLUTION_UNIT));
  if (resolution && *resolution > 0 && std::isfinite(*resolution)) {
    if (const auto mm = detail::millimetres_per_unit(unit ? *unit : 2)) camera.pixels_per_mm = *resolution / *mm;
  }
  camera.pixel_x_dimension = in_range(detail::number(d, detail::entry(d, EXIF_IFD_EXIF, EXIF_TAG_PIXEL_X_DIMENSION)),
                                      "PixelXDimension", 1, 1e6);
  return camera;
}

/// The prior of the principal distance of an image of width × height pixels
/// as read, from the camera's EXIF (see the header comment); nothing when
/// the EXIF has no usable focal length (a note says why when it had one).
inline std::optional<FocalPrior> principal_distance_prior(Camera& camera, int width, int height) {
  const double diagonal = std::hypot(double(width), double(height));
  auto plausible = [&](double c, const std::string& tag) -> std::optional<FocalPrior> {
    if (std::isfinite(c) && c >= 0.1 * diagonal && c <= 100 * diagonal) return FocalPrior{c, tag};
    camera.notes.push_back("EXIF " + tag + " gives a principal distance of " + std::to_string(c) +
                           " px for a " + std::to_string(width) + "×" + std::to_string(height) +
                           " image; ignored as absurd");
    return std::nullopt;
  };
  if (camera.focal_35mm) return plausible(*camera.focal_35mm / kFilmDiagonalMm * diagonal, "FocalLengthIn35mmFilm");
  if (camera.focal_mm && camera.pixels_per_mm) {
    const bool turned = camera.orientation >= 5;  // stored sideways
    const double stored_columns = turned ? height : width;
    const double scale = camera.pixel_x_dimension ? stored_columns / *camera.pixel_x_dimension : 1.0;
    return plausible(*camera.focal_mm * *camera.pixels_per_mm * scale, "FocalLength and FocalPlaneXResolution");
  }
  return std::nullopt;
}

}  // namespace rotkit::legoland::exif
