#pragma once

// Procedural test scenes with exact ground truth, shared by the segment tests and bench/bench_segment.cpp.
// Independent of the synthetic worlds (sim/), which answer other questions.

#include <algorithm>
#include <cmath>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <vector>

namespace maskslam::test {

struct LabelledImage {
  cv::Mat image;  // CV_8UC3
  cv::Mat mask;   // CV_8UC1, 255 = should be rejected
};

/// Smooth random field in [0, 1]: noise at `cell` pixel spacing, bicubically enlarged.
inline cv::Mat smooth_noise(cv::RNG& rng, cv::Size size, int cell) {
  cv::Mat coarse(size.height / cell + 3, size.width / cell + 3, CV_32FC1);
  rng.fill(coarse, cv::RNG::UNIFORM, 0.0f, 1.0f);
  cv::Mat fine;
  cv::resize(coarse, fine, cv::Size(coarse.cols * cell, coarse.rows * cell), 0, 0, cv::INTER_CUBIC);
  return fine(cv::Rect(cell, cell, size.width, size.height)).clone();
}

/// Colour texture with every channel spanning 0..255 at a few-pixel scale, the kind ORB and DIS lock onto.
inline cv::Mat colour_texture(cv::RNG& rng, cv::Size size) {
  cv::Mat texture(size, CV_8UC3);
  rng.fill(texture, cv::RNG::UNIFORM, cv::Scalar::all(0), cv::Scalar::all(256));
  cv::GaussianBlur(texture, texture, cv::Size(0, 0), 1.2);
  cv::normalize(texture.reshape(1), texture.reshape(1), 0, 255, cv::NORM_MINMAX);
  return texture;
}

/// Reddish textured tissue with small specular highlights inside, crossed by grey metallic shafts that
/// enter from the image border (the ground truth). With `vignette` the view is a disc in black and the
/// shafts enter from the disc's edge.
inline LabelledImage endoscope_scene(cv::Size size, unsigned seed, int shafts, bool vignette) {
  cv::RNG rng(seed);
  const cv::Mat shade = smooth_noise(rng, size, 32);
  const cv::Mat detail = smooth_noise(rng, size, 4);
  LabelledImage scene{cv::Mat(size, CV_8UC3), cv::Mat::zeros(size, CV_8UC1)};
  for (int y = 0; y < size.height; ++y) {
    for (int x = 0; x < size.width; ++x) {
      const float light = 0.55f + 0.35f * shade.at<float>(y, x) + 0.2f * (detail.at<float>(y, x) - 0.5f);
      scene.image.at<cv::Vec3b>(y, x) = cv::Vec3b(cv::saturate_cast<uchar>(light * 70), cv::saturate_cast<uchar>(light * 60),
                                                  cv::saturate_cast<uchar>(light * 215));
    }
  }
  const cv::Point2f centre(size.width / 2.0f, size.height / 2.0f);
  const float radius = 0.48f * std::min(size.width, size.height);
  for (int k = 0; k < 6; ++k) {
    const cv::Point spot(int(centre.x + rng.uniform(-0.6f, 0.6f) * radius), int(centre.y + rng.uniform(-0.6f, 0.6f) * radius));
    cv::circle(scene.image, spot, rng.uniform(2, 5), cv::Scalar(250, 250, 255), cv::FILLED, cv::LINE_AA);
  }
  for (int s = 0; s < shafts; ++s) {
    const float angle = float(CV_2PI) * (float(s) + rng.uniform(0.1f, 0.5f)) / float(shafts);
    const cv::Point2f outward(std::cos(angle), std::sin(angle));
    const cv::Point2f entry = centre + 1.6f * std::max(size.width, size.height) * outward;
    const cv::Point2f tip = centre + rng.uniform(0.05f, 0.3f) * radius * outward;
    const cv::Point2f across(-outward.y, outward.x);
    const float half_width = rng.uniform(0.05f, 0.08f) * std::min(size.width, size.height);
    cv::Mat shaft = cv::Mat::zeros(size, CV_8UC1);
    const std::vector<cv::Point> outline = {entry + half_width * across, tip + half_width * across,
                                            tip - half_width * across, entry - half_width * across};
    cv::fillConvexPoly(shaft, outline, cv::Scalar(255), cv::LINE_8);
    for (int y = 0; y < size.height; ++y) {
      for (int x = 0; x < size.width; ++x) {
        if (shaft.at<uchar>(y, x) == 0) continue;
        // A cylinder lit from the camera: bright along the axis, with a narrow specular stripe.
        const float offset = ((cv::Point2f(float(x), float(y)) - tip).dot(across)) / half_width;
        const float lambert = std::sqrt(std::max(0.0f, 1.0f - offset * offset));
        const float grey = 70.0f + 120.0f * lambert + (std::abs(offset - 0.3f) < 0.12f ? 60.0f : 0.0f) +
                           25.0f * (detail.at<float>(y, x) - 0.5f);
        scene.image.at<cv::Vec3b>(y, x) = cv::Vec3b(cv::saturate_cast<uchar>(grey + 8), cv::saturate_cast<uchar>(grey + 4),
                                                    cv::saturate_cast<uchar>(grey));
      }
    }
    scene.mask |= shaft;
  }
  if (vignette) {
    cv::Mat view = cv::Mat::zeros(size, CV_8UC1);
    cv::circle(view, centre, int(radius), cv::Scalar(255), cv::FILLED);
    scene.image.setTo(cv::Scalar::all(0), ~view);
    scene.mask &= view;
  }
  return scene;
}

/// Open water above a textured seabed: the water is a smooth vertical gradient with sensor noise, the seabed
/// a rock texture whose horizon wavers.
inline LabelledImage underwater_scene(cv::Size size, unsigned seed) {
  cv::RNG rng(seed);
  // Rock and reef carry texture at several scales, from boulders to grain.
  const cv::Mat rock = 0.5 * smooth_noise(rng, size, 24) + 0.3 * smooth_noise(rng, size, 8) +
                       0.2 * smooth_noise(rng, size, 3);
  const cv::Mat horizon = smooth_noise(rng, cv::Size(size.width, 1), 40);
  LabelledImage scene{cv::Mat(size, CV_8UC3), cv::Mat::zeros(size, CV_8UC1)};
  cv::Mat noise(size, CV_8UC3);
  rng.fill(noise, cv::RNG::NORMAL, cv::Scalar::all(0), cv::Scalar::all(2));
  for (int x = 0; x < size.width; ++x) {
    const int edge = static_cast<int>(size.height * (0.35 + 0.2 * horizon.at<float>(0, x)));
    for (int y = 0; y < size.height; ++y) {
      cv::Vec3b& pixel = scene.image.at<cv::Vec3b>(y, x);
      if (y < edge) {
        const float depth = float(y) / float(size.height);
        pixel = cv::Vec3b(cv::saturate_cast<uchar>(200 - 60 * depth + noise.at<cv::Vec3b>(y, x)[0]),
                          cv::saturate_cast<uchar>(160 - 40 * depth), cv::saturate_cast<uchar>(60 - 20 * depth));
        scene.mask.at<uchar>(y, x) = 255;
      } else {
        const float r = rock.at<float>(y, x);
        pixel = cv::Vec3b(cv::saturate_cast<uchar>(40 + 160 * r), cv::saturate_cast<uchar>(40 + 170 * r),
                          cv::saturate_cast<uchar>(20 + 150 * r));
      }
    }
  }
  return scene;
}

/// A textured rectangle in the world: origin plus two orthonormal axes spanning width x height metres.
struct TexturedPlane {
  cv::Vec3d origin, axis_u, axis_v;
  double width = 1.0, height = 1.0;
  cv::Mat texture;  // CV_8UC3, spans the rectangle
};

struct PinholeView {
  double focal = 300.0;
  cv::Size size;
  cv::Matx33d R_world_camera = cv::Matx33d::eye();
  cv::Vec3d camera_centre;
};

inline cv::Vec3b bilinear(const cv::Mat& texture, double x, double y) {
  const int x0 = std::min(static_cast<int>(x), texture.cols - 2), y0 = std::min(static_cast<int>(y), texture.rows - 2);
  const double fx = x - x0, fy = y - y0;
  cv::Vec3b out;
  for (int c = 0; c < 3; ++c) {
    const double top = (1 - fx) * texture.at<cv::Vec3b>(y0, x0)[c] + fx * texture.at<cv::Vec3b>(y0, x0 + 1)[c];
    const double bottom = (1 - fx) * texture.at<cv::Vec3b>(y0 + 1, x0)[c] + fx * texture.at<cv::Vec3b>(y0 + 1, x0 + 1)[c];
    out[c] = cv::saturate_cast<uchar>((1 - fy) * top + fy * bottom);
  }
  return out;
}

/// Ray-casts the planes; `label` gets the index of the nearest plane hit (-1 for none).
inline cv::Mat render(const std::vector<TexturedPlane>& planes, const PinholeView& view, cv::Mat& label) {
  cv::Mat image(view.size, CV_8UC3, cv::Scalar::all(0));
  label = cv::Mat(view.size, CV_32SC1, cv::Scalar(-1));
  for (int y = 0; y < view.size.height; ++y) {
    for (int x = 0; x < view.size.width; ++x) {
      const cv::Vec3d ray = view.R_world_camera * cv::Vec3d((x - view.size.width / 2.0 + 0.5) / view.focal,
                                                            (y - view.size.height / 2.0 + 0.5) / view.focal, 1.0);
      double nearest = 1e30;
      for (std::size_t p = 0; p < planes.size(); ++p) {
        const TexturedPlane& plane = planes[p];
        const cv::Vec3d normal = plane.axis_u.cross(plane.axis_v);
        const double along = normal.dot(ray);
        if (std::abs(along) < 1e-9) continue;
        const double distance = normal.dot(plane.origin - view.camera_centre) / along;
        if (distance <= 0.0 || distance >= nearest) continue;
        const cv::Vec3d on_plane = view.camera_centre + distance * ray - plane.origin;
        const double u = on_plane.dot(plane.axis_u) / plane.width, v = on_plane.dot(plane.axis_v) / plane.height;
        if (u < 0.0 || u >= 1.0 || v < 0.0 || v >= 1.0) continue;
        nearest = distance;
        label.at<int>(y, x) = static_cast<int>(p);
        image.at<cv::Vec3b>(y, x) = bilinear(plane.texture, u * (plane.texture.cols - 1), v * (plane.texture.rows - 1));
      }
    }
  }
  return image;
}

/// Two frames of a static world of two non-coplanar textured planes (a wall and a floor) seen by a camera
/// that translates and turns, with a textured box face that moves on its own (`object_motion`, metres,
/// world axes) between the frames. The mask of the second frame is where that object is seen.
struct MotionPair {
  LabelledImage previous, current;
};

inline MotionPair motion_pair(cv::Size size, unsigned seed, cv::Vec3d camera_motion, cv::Vec3d object_motion,
                              bool with_object = true) {
  cv::RNG rng(seed);
  const double focal = 0.9 * size.width;
  std::vector<TexturedPlane> planes = {
      {{-6, -4, 6}, {1, 0, 0}, {0, 1, 0}, 12, 8, colour_texture(rng, cv::Size(400, 270))},
      {{-6, 1.2, 1}, {1, 0, 0}, {0, 0, 1}, 12, 5, colour_texture(rng, cv::Size(400, 170))},
  };
  TexturedPlane object{{-0.45, -0.55, 2.5}, {1, 0, 0}, {0, 1, 0}, 0.8, 0.7, colour_texture(rng, cv::Size(60, 52))};
  MotionPair pair;
  PinholeView view{focal, size, cv::Matx33d::eye(), cv::Vec3d(0, 0, 0)};
  cv::Mat label;
  std::vector<TexturedPlane> scene = planes;
  if (with_object) scene.push_back(object);
  pair.previous.image = render(scene, view, label);
  pair.previous.mask = (label == 2);
  const double yaw = 0.01;
  view.R_world_camera = cv::Matx33d(std::cos(yaw), 0, std::sin(yaw), 0, 1, 0, -std::sin(yaw), 0, std::cos(yaw));
  view.camera_centre = camera_motion;
  object.origin += object_motion;
  scene = planes;
  if (with_object) scene.push_back(object);
  pair.current.image = render(scene, view, label);
  pair.current.mask = (label == 2);
  return pair;
}

/// Intersection over union of two 0/255 masks; 1 when both are empty.
inline double iou(const cv::Mat& a, const cv::Mat& b) {
  const int united = cv::countNonZero(a | b);
  return united == 0 ? 1.0 : double(cv::countNonZero(a & b)) / united;
}

}  // namespace maskslam::test
