#!/usr/bin/env python3
"""Convert the official FoundationStereo (ViT-S) checkpoint into fslam's prior-branch weight file.

    python tools/convert_foundationstereo.py --input model_best_bp2.pth --output prior_vits.pt

The input is the official `model_best_bp2.pth`: a dict {'model': OrderedDict state dict, 'global_step', 'epoch'}
(a bare state dict, and a DataParallel 'module.' prefix, are accepted too). The output keeps the entries of the
prior branch -- `feature.*` (FeatureNet), `cnet.*` (ContextNet), `cam.*` / `sam.*` (context attention) -- under
their official names, checked name by name and shape by shape against foundationstereo_vits_keys.txt (next to
this script); aliased entries (`cnet.layer{2..5}.0.downsample.1.*`, the same tensors as `...norm3.*`) are written
once, under the canonical name. Everything else (cost volume, update block, ...) is dropped.

Output format (read by fslam::net::prior::read_prior_weights): torch.save (zip) of a plain dict {name: Tensor}
plus "__format__": "fslam.prior.foundationstereo-vits.v1". Exit status 0 on success, 2 on any error, with a message
naming the file or the key.
"""

import argparse
import os
import sys

FORMAT = "fslam.prior.foundationstereo-vits.v1"
PREFIXES = ("feature.", "cnet.", "cam.", "sam.")
HERE = os.path.dirname(os.path.abspath(__file__))


class ConversionError(Exception):
    pass


def read_keys(path):
    out = []
    with open(path) as f:
        for line in f:
            line = line.rstrip("\n")
            if not line or line.startswith("#"):
                continue
            name, dtype, shape = line.split("\t")
            out.append((name, dtype, tuple(int(x) for x in shape.split(",")) if shape else ()))
    return out


def read_aliases(path):
    out = {}
    with open(path) as f:
        for line in f:
            if line.startswith("#") or not line.strip():
                continue
            alias, canonical = line.rstrip("\n").split("\t")
            out[alias] = canonical
    return out


def load_checkpoint(path, trust_pickle=False):
    import pickle

    import torch

    if not os.path.isfile(path):
        raise ConversionError(f"input '{path}' does not exist")
    try:
        ckpt = torch.load(path, map_location="cpu", weights_only=not trust_pickle)
    except pickle.UnpicklingError as e:  # readable archive holding objects other than tensors and containers
        raise ConversionError(
            f"'{path}' holds Python objects that weights-only loading refuses "
            f"({str(e)[:200]}); if you trust the file, rerun with --trust-pickle"
        )
    except Exception as e:  # truncated zip, not a torch file
        raise ConversionError(
            f"cannot read '{path}' as a PyTorch checkpoint (truncated or wrong file?): "
            f"{type(e).__name__}: {str(e)[:300]}"
        )
    if isinstance(ckpt, dict) and "model" in ckpt and isinstance(ckpt["model"], dict):
        state = ckpt["model"]
    elif isinstance(ckpt, dict) and any(isinstance(k, str) and k.startswith(PREFIXES) for k in ckpt):
        state = ckpt
    else:
        raise ConversionError(
            f"'{path}' is not a FoundationStereo checkpoint: expected a dict with 'model' "
            f"(a state dict), got {type(ckpt).__name__}"
            + (f" with keys {sorted(map(str, ckpt))[:8]}" if isinstance(ckpt, dict) else "")
        )
    if all(isinstance(k, str) and k.startswith("module.") for k in state):
        state = {k[len("module.") :]: v for k, v in state.items()}
    return state


def convert(state, keys, aliases):
    import torch

    dtypes = {"float32": torch.float32, "float64": torch.float64, "int64": torch.int64}
    out = {}
    for name, dtype, shape in keys:
        if name in aliases:
            continue  # same tensor as its canonical (earlier) name
        if name not in state:
            raise ConversionError(f"checkpoint lacks the entry '{name}'")
        t = state[name]
        if not isinstance(t, torch.Tensor):
            raise ConversionError(f"entry '{name}' is not a tensor ({type(t).__name__})")
        if tuple(t.shape) != shape:
            raise ConversionError(f"entry '{name}' has shape {tuple(t.shape)}, expected {shape}")
        want = dtypes[dtype]
        if t.dtype != want:
            if t.is_floating_point() != want.is_floating_point:
                raise ConversionError(f"entry '{name}' has dtype {t.dtype}, expected {dtype}")
            t = t.to(want)
        out[name] = t.detach().clone().contiguous()
    # An alias present in the checkpoint must hold the same values as its canonical entry.
    for alias, canonical in aliases.items():
        if alias in state and canonical in state and not torch.equal(state[alias], state[canonical]):
            raise ConversionError(f"entry '{alias}' differs from '{canonical}', which it should alias")
    listed = {n for n, _, _ in keys}
    unknown = sorted(k for k in state if k.startswith(PREFIXES) and k not in listed)
    if unknown:
        raise ConversionError(
            f"unexpected prior-branch entry '{unknown[0]}' ({len(unknown)} in all): "
            "not the ViT-S FoundationStereo layout?"
        )
    return out


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--input", required=True, help="official checkpoint (model_best_bp2.pth)")
    parser.add_argument("--output", required=True, help="fslam prior weight file to write")
    parser.add_argument("--keys", default=os.path.join(HERE, "foundationstereo_vits_keys.txt"))
    parser.add_argument("--aliases", default=os.path.join(HERE, "foundationstereo_vits_key_aliases.txt"))
    parser.add_argument(
        "--trust-pickle",
        action="store_true",
        help="load with weights_only=False (runs the file's pickled code: trusted files only)",
    )
    args = parser.parse_args(argv)
    try:
        import torch

        keys = read_keys(args.keys)
        aliases = read_aliases(args.aliases)
        state = load_checkpoint(args.input, args.trust_pickle)
        out = convert(state, keys, aliases)
        dropped = sum(1 for k in state if k not in out and k not in aliases)
        out["__format__"] = FORMAT
        tmp = args.output + ".tmp"
        torch.save(out, tmp, _use_new_zipfile_serialization=True)
        os.replace(tmp, args.output)
    except ConversionError as e:
        print(f"convert_foundationstereo: error: {e}", file=sys.stderr)
        return 2
    except OSError as e:
        print(f"convert_foundationstereo: error: {e}", file=sys.stderr)
        return 2
    n = sum(v.numel() for k, v in out.items() if k != "__format__")
    print(
        f"wrote {args.output}: {len(out) - 1} entries ({n} elements), dropped {dropped} entries not in the prior branch"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
