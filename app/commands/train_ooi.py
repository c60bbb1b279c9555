"""Train the ONNX object-of-interest classifier (EfficientNet-Lite0, new head) on simulator crops and/or photos.

Writes the model and its card (same name, .yaml): classes, input size, normalisation, training data,
held-out accuracy per class, and the PyTorch-vs-onnxruntime score difference. Needs the `[train]` extra.
Without --data it trains on --synthetic object crops and --scene-per-class scene crops (default 300 per class
each) and fine-tunes the backbone's last block; with --data alone on the photos.
"""

from __future__ import annotations

from hpt4m.ooi.onnx_model import DEFAULT_MODEL

HELP = "train the ONNX OOI classifier (needs the [train] extra)"
DEFAULT_SYNTHETIC = 300
DEFAULT_SCENE = 300


def add_arguments(p) -> None:
    p.add_argument("--data", metavar="DIR", help="photo folder DIR/CLASS/*.jpg|png (alone, or mixed with --synthetic)")
    p.add_argument("--synthetic", metavar="N_PER_CLASS", type=int, default=None,
                   help=f"simulator crops per class (default {DEFAULT_SYNTHETIC} without --data, 0 with it)")
    p.add_argument("--scene-per-class", metavar="N", type=int, default=None,
                   help="crops per class cut from simulator camera images of random table-top clutter (objects on a "
                        "table seen from 0.7-3.5 m, neighbours in the box), like the slice search's ROI crops "
                        f"(default {DEFAULT_SCENE} without --data, 0 with it)")
    p.add_argument("--backdrops", metavar="DIR", help="room photos (any depth under DIR) used as the background of half "
                   "the synthetic crops, to look more like a real camera")
    p.add_argument("--out", default=DEFAULT_MODEL, help=f"model file to write (default {DEFAULT_MODEL}); the card goes next to it")
    p.add_argument("--epochs", type=int, default=200, help="epochs of head training on precomputed features with --tune-blocks 0 (default 200)")
    p.add_argument("--tune-blocks", type=int, default=1, metavar="K", help="also fine-tune the backbone's last K blocks "
                   "(0..4) and its head conv on cached trunk outputs (default 1; 0: frozen backbone, linear head)")
    p.add_argument("--tune-epochs", type=int, default=6, help="epochs of fine-tuning with --tune-blocks > 0 (default 6)")
    p.add_argument("--seed", type=int, default=0, help="random seed of data, split and training (default 0)")
    p.add_argument("--input-size", type=int, default=192, help="network input side in pixels (default 192: ROI crops are "
                   "rarely bigger, and five crops classify well within 50 ms on two cores)")
    p.add_argument("--held-out", type=float, default=0.2, help="fraction of each class kept for the accuracy check (default 0.2)")
    p.add_argument("--no-imagenet-prior", action="store_true",
                   help="leave out the backbone's ImageNet head (by default it is kept and blended in as a prior)")
    p.add_argument("--debug-dir", default="/tmp/ooi_debug", help="where to save a contact sheet of training crops ('' = none)")


def run(args) -> int:
    from hpt4m.errors import ConfigError
    from hpt4m.ooi.classify import resolve_model_path
    from hpt4m.ooi.training.train import train_ooi

    synthetic = args.synthetic if args.synthetic is not None else (0 if args.data else DEFAULT_SYNTHETIC)
    scene = args.scene_per_class if args.scene_per_class is not None else (0 if args.data else DEFAULT_SCENE)
    if synthetic < 0 or scene < 0 or args.epochs < 1 or not 32 <= args.input_size <= 512:
        raise ConfigError("--synthetic and --scene-per-class must be >= 0, --epochs >= 1 and --input-size within 32..512")
    card = train_ooi(
        out=resolve_model_path(args.out), data_dir=args.data, synthetic_per_class=synthetic, scene_per_class=scene,
        backdrops_dir=args.backdrops, epochs=args.epochs,
        seed=args.seed, input_size=args.input_size, held_out=args.held_out, debug_dir=args.debug_dir or None,
        tune_blocks=args.tune_blocks, tune_epochs=args.tune_epochs, imagenet_prior=not args.no_imagenet_prior,
    )
    acc = card["held_out_accuracy"]["overall"]
    print(f"held-out accuracy {acc if acc is None else f'{acc:.3f}'}, torch/onnx max diff {card['torch_onnx_max_abs_diff']:.1e}")
    return 0
