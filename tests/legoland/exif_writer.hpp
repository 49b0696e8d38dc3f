#pragma once
// Test helper: JPEG files with an EXIF block written by libexif, with the
// tags a test asks for, or with a corrupt block.

#include <libexif/exif-data.h>
#include <opencv2/imgcodecs.hpp>

#include <cstdlib>
#include <cstring>
#include <fstream>
#include <optional>
#include <string>
#include <vector>

namespace exif_writer {

struct Tags {
  std::optional<unsigned> focal_35mm;             // FocalLengthIn35mmFilm, SHORT
  std::optional<std::pair<unsigned, unsigned>> focal_mm;  // FocalLength, RATIONAL
  std::optional<std::pair<unsigned, unsigned>> focal_plane_x_resolution;
  std::optional<unsigned> focal_plane_unit;       // 2 inch, 3 cm, 4 mm
  std::optional<unsigned> pixel_x_dimension;
  std::optional<unsigned> orientation;            // 1–8
  std::string make, model;
};

inline ExifEntry* add(ExifData* d, ExifIfd ifd, ExifTag tag) {
  ExifEntry* e = exif_entry_new();
  exif_content_add_entry(d->ifd[ifd], e);
  exif_entry_initialize(e, tag);
  exif_entry_unref(e);  // owned by the content now
  return e;
}

inline void add_text(ExifData* d, ExifTag tag, const std::string& text) {
  if (text.empty()) return;
  ExifEntry* e = exif_entry_new();
  ExifMem* mem = exif_mem_new_default();
  e->tag = tag;
  e->format = EXIF_FORMAT_ASCII;
  e->components = text.size() + 1;
  e->size = unsigned(text.size() + 1);
  e->data = static_cast<unsigned char*>(exif_mem_alloc(mem, e->size));
  std::memcpy(e->data, text.c_str(), e->size);
  exif_mem_unref(mem);
  exif_content_add_entry(d->ifd[EXIF_IFD_0], e);
  exif_entry_unref(e);
}

/// The EXIF block (starting "Exif\0\0") with the tags.
inline std::vector<unsigned char> block(const Tags& t) {
  ExifData* d = exif_data_new();
  const ExifByteOrder order = EXIF_BYTE_ORDER_INTEL;
  exif_data_set_byte_order(d, order);
  if (t.focal_35mm) exif_set_short(add(d, EXIF_IFD_EXIF, EXIF_TAG_FOCAL_LENGTH_IN_35MM_FILM)->data, order, ExifShort(*t.focal_35mm));
  if (t.focal_mm) {
    exif_set_rational(add(d, EXIF_IFD_EXIF, EXIF_TAG_FOCAL_LENGTH)->data, order, {t.focal_mm->first, t.focal_mm->second});
  }
  if (t.focal_plane_x_resolution) {
    exif_set_rational(add(d, EXIF_IFD_EXIF, EXIF_TAG_FOCAL_PLANE_X_RESOLUTION)->data, order,
                      {t.focal_plane_x_resolution->first, t.focal_plane_x_resolution->second});
  }
  if (t.focal_plane_unit) {
    exif_set_short(add(d, EXIF_IFD_EXIF, EXIF_TAG_FOCAL_PLANE_RESOLUTION_UNIT)->data, order, ExifShort(*t.focal_plane_unit));
  }
  if (t.pixel_x_dimension) {
    ExifEntry* e = add(d, EXIF_IFD_EXIF, EXIF_TAG_PIXEL_X_DIMENSION);
    if (e->format == EXIF_FORMAT_LONG) {
      exif_set_long(e->data, order, *t.pixel_x_dimension);
    } else {
      exif_set_short(e->data, order, ExifShort(*t.pixel_x_dimension));
    }
  }
  if (t.orientation) exif_set_short(add(d, EXIF_IFD_0, EXIF_TAG_ORIENTATION)->data, order, ExifShort(*t.orientation));
  add_text(d, EXIF_TAG_MAKE, t.make);
  add_text(d, EXIF_TAG_MODEL, t.model);
  unsigned char* data = nullptr;
  unsigned int size = 0;
  exif_data_save_data(d, &data, &size);
  std::vector<unsigned char> out(data, data + size);
  std::free(data);
  exif_data_unref(d);
  return out;
}

/// Writes `image` as a JPEG with `app1` (an EXIF block, or any bytes) as its
/// APP1 segment right after the start of image; none when app1 is empty.
inline void write_jpeg(const std::string& path, const cv::Mat& image, const std::vector<unsigned char>& app1) {
  std::vector<unsigned char> jpeg;
  cv::imencode(".jpg", image, jpeg);
  std::vector<unsigned char> out(jpeg.begin(), jpeg.begin() + 2);  // FF D8
  if (!app1.empty()) {
    const std::size_t length = app1.size() + 2;
    out.insert(out.end(), {0xFF, 0xE1, static_cast<unsigned char>(length >> 8), static_cast<unsigned char>(length & 0xFF)});
    out.insert(out.end(), app1.begin(), app1.end());
  }
  out.insert(out.end(), jpeg.begin() + 2, jpeg.end());
  std::ofstream(path, std::ios::binary).write(reinterpret_cast<const char*>(out.data()), std::streamsize(out.size()));
}

}  // namespace exif_writer
