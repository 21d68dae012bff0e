#pragma once

// One entry point for programs that take a dataset on the command line:
//
//   maskslam::AnySequence sequence = maskslam::open_dataset("tum:/data/rgbd_dataset_freiburg3_walking_xyz");
//   while (auto frame = sequence.next()) { ... }
//
// Specs: "tum:DIR", "kitti:DIR" (dataset/sequences/NN), "euroc:DIR" (containing mav0), "folder:DIR",
// "video:FILE". AnySequence holds any Sequence behind one type, so it also wraps a user's own.

#include <concepts>
#include <cstddef>
#include <memory>
#include <optional>
#include <string>
#include <type_traits>
#include <utility>

#include "maskslam/concepts/sequence.hpp"
#include "maskslam/trajectory.hpp"

namespace maskslam {

/// Settings open_dataset passes on to the readers that use them.
struct DatasetOptions {
  /// tum, euroc: largest time difference (s) between an image and its depth, mask or pose.
  double max_difference = 0.02;
  /// folder: parallel mask folder (matched by stem); empty for none.
  std::string mask_directory;
  /// folder: file with one timestamp per image; empty to use fps.
  std::string timestamps_path;
  /// folder: frames per second (0 means 30); video: overrides the container's rate when non-zero.
  double fps = 0.0;
};

/// A type-erased Sequence; move-only.
class AnySequence {
 public:
  template <Sequence S>
    requires(!std::same_as<std::remove_cvref_t<S>, AnySequence>)
  explicit AnySequence(S sequence) : model_(std::make_unique<Model<S>>(std::move(sequence))) {}

  std::optional<SequenceFrame> next() { return model_->next(); }
  /// The number of frames, when the sequence knows it.
  std::optional<std::size_t> size() const { return model_->size(); }
  /// Ground-truth poses, when the sequence offers them (empty otherwise).
  Trajectory ground_truth() const { return model_->ground_truth(); }

 private:
  struct Concept {
    virtual ~Concept() = default;
    virtual std::optional<SequenceFrame> next() = 0;
    virtual std::optional<std::size_t> size() const = 0;
    virtual Trajectory ground_truth() const = 0;
  };

  template <class S>
  struct Model final : Concept {
    explicit Model(S s) : sequence(std::move(s)) {}
    std::optional<SequenceFrame> next() override { return sequence.next(); }
    std::optional<std::size_t> size() const override {
      if constexpr (requires { std::optional<std::size_t>(sequence.size()); }) {
        return std::optional<std::size_t>(sequence.size());
      } else {
        return std::nullopt;
      }
    }
    Trajectory ground_truth() const override {
      if constexpr (requires { { sequence.ground_truth() } -> std::convertible_to<Trajectory>; }) {
        return sequence.ground_truth();
      } else {
        return {};
      }
    }
    S sequence;
  };

  std::unique_ptr<Concept> model_;
};

static_assert(Sequence<AnySequence>);

/// Opens "tum:DIR", "kitti:DIR", "euroc:DIR", "folder:DIR" or "video:FILE"; InputError for an unknown
/// prefix or a dataset that does not open.
AnySequence open_dataset(const std::string& spec, const DatasetOptions& options = {});

}  // namespace maskslam
