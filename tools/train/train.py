#!/usr/bin/python3
"""Trains one segmentation network on sequence folders, exports it to ONNX, checks the export in cv2.dnn
and evaluates the exported file on held-out sequences; writes <out>.onnx, <out>.json (the manifest) and
the parity reference <out>.parity.png / <out>.parity.bin / <out>.parity_mask.png.

Example (what train_all.sh runs for the endoscope model):
  /usr/bin/python3 tools/train/train.py --arch ternausnet16 --width 0.0625 --size 160x128 \\
      --train data/endoscope/train_* --test data/endoscope/test_* --labels binary --vertical-flip \\
      --epochs 6 --out models/endoscope_ternausnet16_small
"""

import argparse
import hashlib
import json
import math
import os
import shlex
import sys
import time

import cv2
import numpy as np
import onnx
import torch
from onnx import numpy_helper

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

from architectures import ARCHITECTURES, make_optimiser, predict_labels  # noqa: E402
from augment import Transfer, augment  # noqa: E402
from datasets import (DRIVING_CLASSES, LABEL_SCHEMES, cross_validation_split, load_depths,  # noqa: E402
                      load_frame_labels, load_sequence)
from metrics import class_ious, summarise  # noqa: E402
from normalisation import describe, normalise  # noqa: E402
from onnx_export import ABSOLUTE_TOLERANCE, RELATIVE_TOLERANCE, export, parity, run_opencv, run_torch  # noqa: E402

def parse_size(text):
    try:
        width, height = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"'{text}' is not WIDTHxHEIGHT")
    return width, height


# The transfer augmentations (augment.Transfer), all off by default: flag, default, help.
TRANSFER_FLAGS = (
    ("--water-veil", 0.0, "probability of re-veiling an image as sunlit water of a random colour from its depth "
                          "(maskslam-synth's depth/; open water becomes the veil; default 0: off)"),
    ("--open-water", 0.0, "share of the re-veiled images whose scene ends at a visibility cut U[0, 5] m: what lies "
                          "beyond becomes water, labels too (default 0: off)"),
    ("--hue-jitter", 0.0, "rotate the hue about the grey axis by U[-D, D] degrees (default 0: off)"),
    ("--colour-cast", 0.0, "multiply each channel by exp(U[-C, C]): white-balance and grey-world shifts (default 0)"),
    ("--scale-jitter", 1.0, "zoom by a factor in [1/S, S]: crop in, or shrink with mirrored borders (default 1: off)"),
    ("--crop-zoom", 1.0, "crop in by a factor U[1, Z] and scale the window to the input (default 1: off)"),
    ("--blur", 0.0, "probability of a Gaussian blur of sigma U[0.5, 2] pixels (default 0)"),
    ("--jpeg", 0.0, "probability of a JPEG round trip at quality U[20, 90] (default 0)"),
)


def parse_arguments(argv):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--arch", required=True, choices=sorted(ARCHITECTURES))
    p.add_argument("--width", type=float, default=1.0, help="channel multiplier (1 = the seed's network)")
    p.add_argument("--size", type=parse_size, required=True, help="network input WIDTHxHEIGHT")
    p.add_argument("--train", nargs="+", required=True, help="training sequence folders (split by --folds)")
    p.add_argument("--test", nargs="*", default=[], help="held-out sequence folders (never trained on)")
    p.add_argument("--labels", choices=LABEL_SCHEMES, default="binary")
    p.add_argument("--folds", type=int, default=4, help="cross-validation folds over the training sequences")
    p.add_argument("--fold", type=int, default=0, help="which fold validates; -1: train on all, no validation")
    p.add_argument("--every", type=int, default=1, help="use every N-th frame of each sequence")
    p.add_argument("--epochs", type=int, required=True)
    p.add_argument("--batch", type=int, default=8)
    p.add_argument("--lr", type=float, default=1e-3, help="initial learning rate (cosine decay to 0)")
    p.add_argument("--warmup-epochs", type=float, default=0.0,
                   help="ramp the learning rate linearly from 0 over this many epochs, then the cosine decay")
    p.add_argument("--weight-decay", type=float, default=0.0)
    p.add_argument("--dropout", type=float, help="FCN8s only: dropout after fc6 and fc7 (FCN's default 0.5)")
    p.add_argument("--vertical-flip", action="store_true", help="also flip vertically (no 'up' in the domain)")
    p.add_argument("--jitter", type=float, default=0.2,
                   help="brightness, contrast and saturation factors in [1 - J, 1 + J] (default 0.2)")
    p.add_argument("--noise-sigma", type=float, default=6.0,
                   help="Gaussian noise of a sigma in [0, S] grey levels (default 6)")
    for flag, default, text in TRANSFER_FLAGS:
        p.add_argument(flag, type=float, default=default, help=text)
    p.add_argument("--vgg16-checkpoint", help="torchvision vgg16 state dict to start the encoder from")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--out", required=True, help="output path prefix (…/name): writes name.onnx, name.json, …")
    p.add_argument("--data-recipe", default="", help="how the sequences were made, for the manifest")
    p.add_argument("--checkpoint", help="also save the trained torch state dict to this file")
    p.add_argument("--init-from", help="start from these weights (a --checkpoint state dict or an ONNX file "
                                       "written by train.py whose initialisers are all the parameters)")
    return p.parse_args(argv)


def load_initial_weights(network, path):
    """Loads every parameter from `path` and describes where they came from, for the manifest. An ONNX
    file only qualifies when the exporter kept each parameter as an initialiser under its own name: true
    without batch norm (FCN8s, U-Net, TernausNet-16), false where folding merged layers (ICNet), which the
    strict load reports."""
    if path.endswith(".onnx"):
        state = {t.name: torch.from_numpy(numpy_helper.to_array(t).copy()) for t in onnx.load(path).graph.initializer}
        state = {k: v for k, v in state.items() if k in network.state_dict()}
    else:
        state = torch.load(path, map_location="cpu")
    try:
        network.load_state_dict(state, strict=True)
    except RuntimeError as error:
        raise SystemExit(f"--init-from {path}: does not hold this network's parameters ({error})")
    with open(path, "rb") as f:
        origin = {"file": path, "sha256": hashlib.sha256(f.read()).hexdigest()}
    manifest_path = os.path.splitext(path)[0] + ".json"
    if os.path.exists(manifest_path):
        with open(manifest_path) as f:
            earlier = json.load(f)
        # The file may be replaced by this run's output; its recipe keeps the chain reproducible.
        origin.update({"command": earlier.get("command"), "epochs": earlier["training"]["epochs"],
                       "final_loss": earlier["training"]["loss_per_epoch"][-1],
                       "test_iou": earlier["evaluation"].get("test", {}).get("iou")})
    return origin


def load_all(folders, size, scheme, every):
    images, labels = zip(*(load_sequence(folder, size, scheme, every) for folder in folders))
    return np.concatenate(images), np.concatenate(labels)


def to_input(images, normalisation):
    return normalise(torch.from_numpy(images).permute(0, 3, 1, 2).float(), normalisation)


def learning_rate_schedule(optimiser, steps, warmup_steps):
    """Cosine decay to 0 over all steps, after an optional linear ramp. The ramp is for --init-from: a
    fresh RMSProp divides the first gradients by a near-zero running square, so its first steps are ~10x
    the rate in every weight; at 1e-4 that undid most of a trained FCN8s (training loss 0.094 -> 0.339
    after one epoch)."""
    if warmup_steps == 0:
        return torch.optim.lr_scheduler.CosineAnnealingLR(optimiser, steps)

    def factor(step):
        if step < warmup_steps:
            return step / warmup_steps
        # A ramp as long as the run (--quick: one epoch) leaves no decay steps; the final step() still asks.
        return 0.5 * (1 + math.cos(math.pi * min(1.0, (step - warmup_steps) / max(1, steps - warmup_steps))))
    return torch.optim.lr_scheduler.LambdaLR(optimiser, factor)


def transfer_options(args):
    return Transfer(water_veil=args.water_veil, open_water=args.open_water, hue=args.hue_jitter, colour_cast=args.colour_cast,
                    scale=args.scale_jitter, crop_zoom=args.crop_zoom, blur=args.blur, jpeg=args.jpeg)


def train(network, arch, images, labels, args, log, depths=None):
    generator = torch.Generator().manual_seed(args.seed)
    optimiser = make_optimiser(arch.optimiser, network.parameters(), args.lr, args.weight_decay)
    steps_per_epoch = (len(images) + args.batch - 1) // args.batch
    schedule = learning_rate_schedule(optimiser, args.epochs * steps_per_epoch,
                                      round(args.warmup_epochs * steps_per_epoch))
    image_tensor = torch.from_numpy(images).permute(0, 3, 1, 2)
    label_tensor = torch.from_numpy(labels)
    depth_tensor = None if depths is None else torch.from_numpy(depths)
    transfer = transfer_options(args)
    losses = []
    for epoch in range(args.epochs):
        network.train()
        order = torch.randperm(len(images), generator=generator)
        total, started = 0.0, time.time()
        for start in range(0, len(images), args.batch):
            chosen = order[start:start + args.batch]
            batch_images, batch_labels = augment(image_tensor[chosen].float(), label_tensor[chosen].long(),
                                                 generator, vertical_flip=args.vertical_flip, jitter=args.jitter,
                                                 noise_sigma=args.noise_sigma,
                                                 depths=None if depth_tensor is None else depth_tensor[chosen],
                                                 transfer=transfer)
            loss = arch.loss(network(normalise(batch_images, arch.normalisation)), batch_labels)
            optimiser.zero_grad()
            loss.backward()
            optimiser.step()
            schedule.step()
            total += float(loss) * len(chosen)
        losses.append(total / len(images))
        log(f"epoch {epoch + 1}/{args.epochs}: loss {losses[-1]:.4f} ({time.time() - started:.0f} s)")
    return losses


def reject_class(arch):
    return 1 if arch.output == "logit" else DRIVING_CLASSES.index("moving_object")


def evaluate(decisions, labels, arch):
    """Scores of the reject mask (and, for class outputs, every class's IoU)."""
    reject = reject_class(arch)
    result = summarise([d == reject for d in decisions], [t == reject for t in labels])
    if arch.output == "classes":
        result["class_iou"] = dict(zip(DRIVING_CLASSES, class_ious(decisions, labels, len(DRIVING_CLASSES))))
    return result


def decide(scores, arch):
    return predict_labels(torch.from_numpy(scores), arch.output).numpy()


def decide_at_frame_size(scores, frame_labels, arch):
    """Decisions at each frame's resolution the way the C++ OnnxSegmenter makes them: logits resized
    bilinearly, then thresholded; class ids from the arg max at network resolution, resized by nearest."""
    decisions = []
    for score, label in zip(scores, frame_labels):
        size = (label.shape[1], label.shape[0])
        if arch.output == "logit":
            decisions.append((cv2.resize(score[0], size, interpolation=cv2.INTER_LINEAR) > 0).astype(np.uint8))
        else:
            decisions.append(cv2.resize(score.argmax(axis=0).astype(np.uint8), size, interpolation=cv2.INTER_NEAREST))
    return decisions


def torch_scores(network, images, arch, batch=8):
    return np.concatenate([run_torch(network, to_input(images[i:i + batch], arch.normalisation).numpy())
                           for i in range(0, len(images), batch)])


def write_parity(prefix, network, image, arch):
    """One reference image at the network's input size, torch's raw output for it (float32, C order,
    shape in the manifest) and the mask the segmenter should produce (255 = reject)."""
    inputs = to_input(image[None], arch.normalisation).numpy()
    scores = run_torch(network, inputs)
    cv2.imwrite(prefix + ".parity.png", cv2.cvtColor(image, cv2.COLOR_RGB2BGR))
    scores.astype("<f4").tofile(prefix + ".parity.bin")
    reject = decide(scores, arch)[0] == reject_class(arch)
    cv2.imwrite(prefix + ".parity_mask.png", np.where(reject, 255, 0).astype(np.uint8))
    return list(scores.shape)


def main(argv):
    args = parse_arguments(argv)
    torch.set_num_threads(args.threads)
    torch.manual_seed(args.seed)
    arch = ARCHITECTURES[args.arch]
    name = os.path.basename(args.out)
    log = lambda message: print(f"[{name}] {message}", flush=True)  # noqa: E731
    width, height = args.size
    classes = len(DRIVING_CLASSES) if args.labels == "driving_classes" else 1
    if (arch.output == "classes") != (classes > 1):
        raise SystemExit(f"--arch {args.arch} outputs {arch.output}; --labels {args.labels} does not fit it")
    if args.dropout is not None and args.arch != "fcn8s":
        raise SystemExit("--dropout applies to fcn8s only")
    network = arch.build(args.width, classes, **({} if args.dropout is None else {"dropout": args.dropout}))
    if width % network.multiple or height % network.multiple:
        raise SystemExit(f"--size {width}x{height}: {args.arch} needs multiples of {network.multiple}")
    if args.vgg16_checkpoint:
        if not arch.has_vgg16_encoder:
            raise SystemExit(f"--vgg16-checkpoint: {args.arch} has no VGG16 encoder")
        network.encoder.load_torchvision(args.vgg16_checkpoint)
    init_origin = load_initial_weights(network, args.init_from) if args.init_from else None

    if args.fold < 0:
        training, validation = sorted(args.train), []
    else:
        training, validation = cross_validation_split(args.train, args.folds, args.fold)
    started = time.time()
    train_images, train_labels = load_all(training, args.size, args.labels, args.every)
    log(f"{len(train_images)} training images from {len(training)} sequences, {args.threads} threads")
    depths = None
    if args.water_veil:
        per_sequence = [load_depths(folder, args.size, args.every) for folder in training]
        if any(d is None for d in per_sequence):
            raise SystemExit("--water-veil needs the depth/ folder of every training sequence")
        depths = np.concatenate(per_sequence)
    losses = train(network, arch, train_images, train_labels, args, log, depths)
    training_seconds = time.time() - started

    os.makedirs(os.path.dirname(os.path.abspath(args.out)), exist_ok=True)
    if args.checkpoint:
        torch.save(network.state_dict(), args.checkpoint)
    onnx_path = args.out + ".onnx"
    export(network, onnx_path, width, height)
    results = {}
    worst_difference, worst_ratio = None, 0.0
    for split, folders in (("validation", validation), ("test", args.test)):
        if not folders:
            continue
        images, labels = load_all(folders, args.size, args.labels, 1)
        reference = torch_scores(network, images, arch)
        exported = run_opencv(onnx_path, to_input(images, arch.normalisation).numpy())
        difference, ratio = parity(reference, exported)
        worst_difference = max(difference, worst_difference or 0.0)
        worst_ratio = max(ratio, worst_ratio)
        # The shipped file is what is scored: the decisions come from cv2.dnn's output.
        frame_labels = [label for folder in folders for label in load_frame_labels(folder, args.labels)]
        results[split] = {"sequences": [os.path.basename(f) for f in folders],
                          **evaluate(decide_at_frame_size(exported, frame_labels, arch), frame_labels, arch),
                          "at_network_resolution": evaluate(decide(exported, arch), labels, arch)}
        log(f"{split}: IoU {results[split]['iou']:.4f} Dice {results[split]['dice']:.4f} "
            f"pixel accuracy {results[split]['pixel_accuracy']:.4f} ({len(images)} images at frame resolution)")
        if split == "test":
            output_shape = write_parity(args.out, network, images[0], arch)

    manifest = {
        "name": name,
        "architecture": args.arch,
        "source": arch.seed,
        "width_multiplier": args.width,
        "parameters": sum(p.numel() for p in network.parameters()),
        "onnx": os.path.basename(onnx_path),
        "onnx_opset": 11,
        "input": {"shape": [1, 3, height, width], "channel_order": "RGB", "value_range": "0..255 before normalisation",
                  "normalisation": describe(arch.normalisation), "resize_from_frame": "area"},
        "output": {"kind": arch.output, "shape": [1, classes, height, width],
                   "decision": "sigmoid(logit) > 0.5, i.e. logit > 0" if arch.output == "logit" else "argmax",
                   "classes": list(DRIVING_CLASSES) if classes > 1 else ["keep", "reject"],
                   "reject_classes": [reject_class(arch)]},
        "labels": args.labels,
        "training": {
            "data_recipe": args.data_recipe,
            "sequences": [os.path.basename(f) for f in training],
            "validation_sequences": [os.path.basename(f) for f in validation],
            "images": int(len(train_images)), "every_nth_frame": args.every,
            "epochs": args.epochs, "batch": args.batch,
            **({} if args.dropout is None else {"dropout": args.dropout}),
            "optimiser": arch.optimiser, "learning_rate": args.lr,
            "schedule": (f"linear from 0 over {args.warmup_epochs:g} epochs, then cosine to 0"
                         if args.warmup_epochs else "cosine to 0 over all steps"),
            "weight_decay": args.weight_decay,
            "augmentation": ", ".join(["h-flip"] + (["v-flip"] if args.vertical_flip else []) +
                                      transfer_options(args).describe() +
                                      [f"brightness/contrast/saturation x[{1 - args.jitter:g}, {1 + args.jitter:g}]",
                                       f"Gaussian noise sigma U[0, {args.noise_sigma:g}]"]),
            "encoder_init": ("every parameter from init_from" if init_origin else
                             args.vgg16_checkpoint or "random (no ImageNet weights: trained from scratch)"),
            **({} if init_origin is None else {"init_from": init_origin}),
            "seed": args.seed, "threads": args.threads, "loss_per_epoch": [round(v, 5) for v in losses],
            "seconds": round(training_seconds, 1),
        },
        "evaluation": {"resolution": "each frame's own (the rendered size); masks made as OnnxSegmenter makes "
                                     "them: frame area-resized to the input, logits resized bilinearly and "
                                     "thresholded at 0 / class arg max resized by nearest neighbour. "
                                     "at_network_resolution: labels resized to the network input instead",
                       "scored_with": "cv2.dnn on the exported ONNX file", **results},
        "parity": {"max_abs_difference_torch_vs_cv2_dnn": worst_difference,
                   "tolerance": {"absolute": ABSOLUTE_TOLERANCE, "relative": RELATIVE_TOLERANCE,
                                 "rule": "|cv2.dnn - torch| <= absolute + relative |torch| at every output value"},
                   "max_difference_over_bound": worst_ratio,
                   "image": name + ".parity.png", "scores": name + ".parity.bin",
                   "scores_format": "float32 little-endian, C order", "scores_shape": output_shape,
                   "mask": name + ".parity_mask.png"} if args.test else None,
        "command": shlex.join(["/usr/bin/python3", "tools/train/train.py", *argv]),
        "reproduce_all": "tools/train/train_all.sh (renders the sequences, trains and checks all shipped models)",
    }
    with open(args.out + ".json", "w") as f:
        json.dump(manifest, f, indent=2)
        f.write("\n")
    log(f"wrote {onnx_path} ({os.path.getsize(onnx_path) / 1e6:.2f} MB) and {args.out}.json "
        f"in {time.time() - started:.0f} s; max |cv2.dnn - torch| {worst_difference}, "
        f"{worst_ratio:.3f} of the bound")
    if worst_ratio > 1:
        raise SystemExit(f"{onnx_path}: cv2.dnn differs from torch by more than {ABSOLUTE_TOLERANCE} + "
                         f"{RELATIVE_TOLERANCE} |torch| (max |difference| {worst_difference})")


if __name__ == "__main__":
    main(sys.argv[1:])
