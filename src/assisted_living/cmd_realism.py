"""`assisted-living realism`: compare synthetic and real skeletons; fit the synthesiser.

  assisted-living realism --out docs/realism.md              # report, current calibration
  assisted-living realism --calibrate --out docs/realism.md  # fit, save, then report

Compares the literature-prior synthesiser ("before") and the calibrated one ("after")
with real CAD-60 (still, talking on the phone, working on computer) and UTKinect (walk,
sitDown): bone lengths, jitter spectra while standing still, ranges of the 206 features,
and a real-vs-synthetic domain classifier's AUC. Plots go next to the report, in
<report stem>/ (docs/realism/). ``--calibrate`` fits the tracker profiles, sensor noise and
postural sway to the real data (docs/synthesis.md) and rewrites
src/assisted_living/synthesis/calibration.json; only summary statistics are stored.
"""
import json
import pathlib
import sys
import time

import numpy as np

PRIOR, CALIBRATED = "prior", "calibrated"
DURATION_S = {"cad60": 30.0, "walking": 8.0, "sitting down": 4.0}


def add_arguments(parser):
    parser.add_argument("--out", default="docs/realism.md", help="report (Markdown) to write")
    parser.add_argument("--data-dir", help="folder of the datasets (default: $ASSISTED_LIVING_DATA,"
                                           " else ../shared/datasets)")
    parser.add_argument("--calibrate", action="store_true",
                        help="fit the synthesiser to the real data first and save calibration.json")
    parser.add_argument("--subjects", type=int, default=8,
                        help="synthetic subjects per activity and variant (default 8)")
    parser.add_argument("--seed", type=int, default=77, help="synthetic population seed")
    parser.add_argument("--max-evaluations", type=int, default=500,
                        help="budget of the noise and sway fit (default 500 simulations)")


def _duration(pair):
    return DURATION_S.get(pair.name, DURATION_S.get(pair.dataset, 10.0))


def _calibrate(real, args, log):
    from .synthesis import calibration, realism
    t0 = time.time()
    bones = {"openni15": {**realism.bone_lengths(_cad(real)), **realism.width_bones(_cad(real))},
             "kinect20": {**realism.bone_lengths(_utk(real)), **realism.width_bones(_utk(real))}}
    profiles = realism.fit_profiles(bones)
    log(f"calibration: tracker profiles fitted ({time.time() - t0:.1f} s); fitting noise and sway")
    fit = realism.fit_noise_and_sway(
        real["standing still"], profiles["openni15"], calibration.sensor_model(PRIOR),
        calibration.sway_params(PRIOR), args.max_evaluations,
        progress=lambda i, e: log(f"  fit {i}: loss {e:.4f}") if i % 25 == 0 else None)
    partial = {"version": 1, "sensor": fit["sensor"], "sway": fit["sway"], "profiles": profiles}
    utk_pairs = [p for p in realism.PAIRS if p.dataset == "utkinect"]
    scale = realism.fit_noise_scale(_utk(real), utk_pairs, calibration=partial)
    log(f"calibration: Kinect SDK noise scale {scale:.2f}")
    values = {"sensor": fit["sensor"], "sway": fit["sway"], "profiles": profiles,
              "noise_scale": {"openni15": 1.0, "kinect20": round(scale, 4)},
              "provenance": {
                  "command": "assisted-living realism --calibrate",
                  "profiles": "median bone lengths of CAD-60 still/phone/computer (openni15) and "
                              f"UTKinect walk/sitDown (kinect20) over an assumed "
                              f"{realism.ASSUMED_MEAN_HEIGHT} m mean stature",
                  "noise_and_sway": "Nelder-Mead least squares on band log-ASDs of CAD-60 still "
                                    f"({len(real['standing still'])} sequences) vs simulations "
                                    "at the same distances and facing",
                  "noise_scale": "kinect20: matches the median within-sequence bone-length sd "
                                 "of UTKinect walk/sitDown",
                  "loss_start": round(fit["loss_start"], 5), "loss_end": round(fit["loss_end"], 5),
                  "evaluations": fit["evaluations"],
                  "real_distances_m": [round(d, 3) for d in fit["distances_m"]]}}
    calibration.save_calibration(values)
    log(f"calibration: saved {calibration.CALIBRATION_FILE} ({time.time() - t0:.0f} s, "
        f"loss {fit['loss_start']:.4f} -> {fit['loss_end']:.4f})")
    return values


def _cad(real):
    return [s for name in ("standing still", "talking on the phone", "working on computer")
            for s in real[name]]


def _utk(real):
    return real["walking"] + real["sitting down"]


def run(args) -> int:
    import matplotlib
    matplotlib.use("Agg")
    from .synthesis import calibration, realism
    out = pathlib.Path(args.out)
    plots = out.with_suffix("")
    plots.mkdir(parents=True, exist_ok=True)

    def log(message):
        print(message, file=sys.stderr, flush=True)
    try:
        real = realism.load_real(args.data_dir)
    except (FileNotFoundError, ValueError) as exc:
        print(f"realism: {exc}", file=sys.stderr)
        return 2
    if args.calibrate:
        _calibrate(real, args, log)
    cal = calibration.load_calibration()
    if cal is None:
        log("realism: no calibration.json yet: 'after' equals the prior (run with --calibrate)")
    t0 = time.time()
    synth = {}
    for kind in (PRIOR, CALIBRATED):
        for i, pair in enumerate(realism.PAIRS):
            synth[kind, pair.name] = realism.synthetic_set(pair, kind, args.subjects,
                                                           args.seed + i, _duration(pair),
                                                           real[pair.name])
    log(f"realism: synthetic sets ({time.time() - t0:.0f} s)")
    results = _compare(real, synth, realism, log)
    _plots(results, real, synth, plots, realism)
    text = _report(results, cal, args, out, plots, realism)
    from .sequence_io import atomic_write_text
    atomic_write_text(out, text)
    atomic_write_text(plots / "summary.json", json.dumps(results["summary"], indent=1) + "\n")
    log(f"realism: wrote {out} and {plots}/ ({time.time() - t0:.0f} s)")
    print(_auc_table(results))
    return 0


def _compare(real, synth, realism, log):
    res = {"bones": {}, "auc": {}, "ranges": {}, "spectra": {}, "summary": {}}
    for dataset, model_real in (("openni15", _cad(real)), ("kinect20", _utk(real))):
        res["bones"][dataset] = {"real": {**realism.bone_lengths(model_real),
                                          **realism.width_bones(model_real)}}
        for kind in (PRIOR, CALIBRATED):
            seqs = [s for p in realism.PAIRS if realism.JOINT_MODEL[p.dataset] == dataset
                    for s in synth[kind, p.name]]
            res["bones"][dataset][kind] = {**realism.bone_lengths(seqs), **realism.width_bones(seqs)}
    freqs, res["spectra"]["real"] = realism.spectra(real["standing still"])
    res["spectra"]["freqs"] = freqs
    for kind in (PRIOR, CALIBRATED):
        res["spectra"][kind] = realism.spectra(synth[kind, "standing still"])[1]
    for pair in realism.PAIRS:
        every = 3 if pair.dataset == "cad60" else 1
        f_real = realism.features(real[pair.name], pair.dataset, every)
        for kind in (PRIOR, CALIBRATED):
            f_syn = realism.features(synth[kind, pair.name], pair.dataset, every)
            res["auc"][pair.name, kind] = realism.domain_auc(f_real, f_syn)
            res["ranges"][pair.name, kind] = realism.range_agreement(np.vstack(f_real),
                                                                     np.vstack(f_syn))
            log(f"realism: {pair.name} {kind}: AUC {res['auc'][pair.name, kind]:.3f}")
    res["summary"] = {"auc": {f"{name} / {kind}": round(v, 4)
                              for (name, kind), v in res["auc"].items()}}
    return res


def _auc_table(res):
    from .synthesis.realism import PAIRS
    lines = ["| activity (real set) | AUC before calibration | AUC after calibration |",
             "|---|---|---|"]
    for p in PAIRS:
        lines.append(f"| {p.name} ({p.dataset} `{p.real_label}`) | {res['auc'][p.name, PRIOR]:.3f} "
                     f"| {res['auc'][p.name, CALIBRATED]:.3f} |")
    return "\n".join(lines)


def _plots(res, real, synth, folder, realism):
    import matplotlib.pyplot as plt
    colours = {"real": "k", PRIOR: "tab:orange", CALIBRATED: "tab:blue"}
    for dataset, title in (("openni15", "CAD-60 (NiTE, 15 joints)"),
                           ("kinect20", "UTKinect (Kinect SDK, 20 joints)")):
        table = res["bones"][dataset]
        names = list(table["real"])
        fig, ax = plt.subplots(figsize=(12, 4))
        for k, kind in enumerate(("real", PRIOR, CALIBRATED)):
            data = [table[kind][n][:, 0] if len(table[kind][n]) else [np.nan] for n in names]
            pos = np.arange(len(names)) * 4 + k
            ax.boxplot(data, positions=pos, widths=0.8, patch_artist=True,
                       boxprops={"facecolor": colours[kind], "alpha": 0.5},
                       medianprops={"color": colours[kind]}, showfliers=False)
        ax.set_xticks(np.arange(len(names)) * 4 + 1)
        ax.set_xticklabels(names, rotation=60, ha="right", fontsize=7)
        ax.set_ylabel("per-sequence median length (m)")
        ax.set_title(f"Bone lengths: {title}; black real, orange prior, blue calibrated")
        fig.tight_layout()
        fig.savefig(folder / f"bones_{dataset}.png", dpi=90)
        plt.close(fig)
    sp = res["spectra"]
    fig, axes = plt.subplots(2, 3, figsize=(12, 7), sharex=True)
    for r, frame in enumerate(("sensor", "torso")):
        for c, axis in enumerate(realism.AXES):
            ax = axes[r, c]
            for kind in ("real", PRIOR, CALIBRATED):
                for group, style in zip(realism.JOINT_GROUPS, ("-", "--", ":")):
                    ax.loglog(sp["freqs"][1:], sp[kind][frame, group][c, 1:] * 1000, style,
                              color=colours[kind], lw=1,
                              label=f"{kind} {group}" if (r, c) == (0, 0) else None)
            ax.set_title(f"{'positions' if frame == 'sensor' else 'relative to torso'}, {axis}",
                         fontsize=9)
            ax.set_ylabel("ASD (mm/sqrt(Hz))")
    for ax in axes[1]:
        ax.set_xlabel("frequency (Hz)")
    axes[0, 0].legend(fontsize=6)
    fig.suptitle("Standing still: CAD-60 'still' (black) vs synthetic (orange prior, blue calibrated)")
    fig.tight_layout()
    fig.savefig(folder / "spectra_still.png", dpi=90)
    plt.close(fig)
    groups = realism.feature_groups()
    fig, axes = plt.subplots(1, len(realism.PAIRS), figsize=(15, 3.5), sharey=True)
    for ax, pair in zip(axes, realism.PAIRS):
        for k, kind in enumerate((PRIOR, CALIBRATED)):
            cov = res["ranges"][pair.name, kind]["coverage"]
            vals = [cov[s].mean() for s in groups.values()]
            ax.bar(np.arange(len(groups)) + 0.4 * k, vals, 0.4, color=colours[kind], label=kind)
        ax.set_xticks(np.arange(len(groups)) + 0.2)
        ax.set_xticklabels(list(groups), rotation=60, ha="right", fontsize=7)
        ax.set_title(pair.name, fontsize=9)
        ax.set_ylim(0, 1)
    axes[0].set_ylabel("real frames inside synthetic 1-99% range")
    axes[0].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(folder / "feature_ranges.png", dpi=90)
    plt.close(fig)
    fig, ax = plt.subplots(figsize=(7, 3.5))
    for k, kind in enumerate((PRIOR, CALIBRATED)):
        ax.bar(np.arange(len(realism.PAIRS)) + 0.4 * k,
               [res["auc"][p.name, kind] for p in realism.PAIRS], 0.4, color=colours[kind],
               label=f"{kind}")
    ax.axhline(0.5, color="k", lw=0.8, ls="--")
    ax.set_xticks(np.arange(len(realism.PAIRS)) + 0.2)
    ax.set_xticklabels([p.name for p in realism.PAIRS], rotation=20, fontsize=8)
    ax.set_ylim(0.4, 1.0)
    ax.set_ylabel("domain classifier AUC")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(folder / "domain_auc.png", dpi=90)
    plt.close(fig)


def _fmt_bones(table, realism):
    lines = ["| bone | real median [min-max over sequences] (m) | prior | calibrated | "
             "within-sequence sd real / calibrated (mm) |", "|---|---|---|---|---|"]
    for name, rows in table["real"].items():
        if not len(rows):
            continue
        cells = [f"{np.median(rows[:, 0]):.3f} [{rows[:, 0].min():.3f}-{rows[:, 0].max():.3f}]"]
        for kind in (PRIOR, CALIBRATED):
            r = table[kind][name]
            cells.append(f"{np.median(r[:, 0]):.3f} [{r[:, 0].min():.3f}-{r[:, 0].max():.3f}]"
                         if len(r) else "-")
        sd_c = table[CALIBRATED][name]
        cells.append(f"{np.median(rows[:, 1]) * 1000:.1f} / "
                     f"{np.median(sd_c[:, 1]) * 1000 if len(sd_c) else float('nan'):.1f}")
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def _fmt_spectra(res, realism):
    sp = res["spectra"]
    bands = [f"{lo:g}-{hi:g} Hz" for lo, hi in realism.BANDS_HZ]
    lines = ["| frame, joints, axis | " + " | ".join(bands) + " |",
             "|---|" + "---|" * len(bands)]
    for frame in ("sensor", "torso"):
        for group in realism.JOINT_GROUPS:
            for c, axis in enumerate(realism.AXES):
                row = []
                values = {k: np.exp(realism.band_values(sp["freqs"], sp[k][frame, group]))[c] * 1000
                          for k in ("real", PRIOR, CALIBRATED)}
                for b in range(len(bands)):
                    row.append(f"{values['real'][b]:.2f} / {values[PRIOR][b]:.2f} / "
                               f"{values[CALIBRATED][b]:.2f}")
                lines.append(f"| {frame}, {group}, {axis} | " + " | ".join(row) + " |")
    return "\n".join(lines)


def _fmt_ranges(res, realism):
    groups = realism.feature_groups()
    lines = ["| activity | variant | " + " | ".join(groups) + " | all 206 |",
             "|---|---|" + "---|" * (len(groups) + 1)]
    for pair in realism.PAIRS:
        for kind in (PRIOR, CALIBRATED):
            r = res["ranges"][pair.name, kind]
            cells = [f"{r['coverage'][s].mean():.2f} ({np.median(np.abs(r['shift'][s])):.1f})"
                     for s in groups.values()]
            cells.append(f"{r['coverage'].mean():.2f} ({np.median(np.abs(r['shift'])):.1f})")
            lines.append(f"| {pair.name} | {kind} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def _report(res, cal, args, out, plots, realism):
    rel = plots.name
    cal_text = json.dumps({k: cal[k] for k in ("sensor", "sway", "noise_scale") if k in cal},
                          indent=1) if cal else "(none)"
    prov = json.dumps(cal.get("provenance", {}), indent=1) if cal else "(none)"
    return f"""# Realism of the synthetic skeletons

Generated by `assisted-living realism{' --calibrate' if args.calibrate else ''} --out {args.out}`
(seed {args.seed}, {args.subjects} synthetic subjects per activity and variant). Do not edit by
hand: rerun the command. It compares real skeletons with synthetic people doing the same
activity, for two variants of the synthesiser:

* **prior** ("before calibration"): literature values only: Winter's (2009) body
  proportions, Kinect depth noise after Khoshelham and Oude Elberink (2012), a small
  postural sway (docs/synthesis.md);
* **calibrated** ("after calibration"): tracker profiles, sensor noise and postural sway
  fitted to the real data as described in docs/synthesis.md, "Calibration".

Real data (read from `../shared/datasets`, never copied; only the statistics below leave
it): CAD-60 `still`, `talking on the phone`, `working on computer` (4 subjects, NiTE,
15 joints, 30 fps) and UTKinect `walk`, `sitDown` (10 subjects x 2 trials, Kinect SDK,
20 joints, 5-7.5 skeletons/s; the synthetic sequences are resampled at the same irregular
frame steps). The synthetic people are drawn from the synthesiser's own distributions
(any viewpoint, 2.2-4.2 m, Kinect on a robot at 0.9-1.3 m), not tuned to these recordings.

## Domain classifier (real vs synthetic frames of the same activity)

Gradient-boosted trees on the 206 features of each frame (UTKinect mapped to 15 joints,
t_w = 1 frame as in the thesis; CAD-60 every 3rd frame, t_w = 10), whole sequences held
out (up to 5 folds), out-of-fold ROC AUC. 0.5 = indistinguishable, 1.0 = perfectly
separable.

{_auc_table(res)}

![domain classifier AUC]({rel}/domain_auc.png)

## Bone lengths

Per-sequence median length of every bone (and the hip and shoulder widths), real vs
synthetic; the last column is the typical spread of one bone's length within one
sequence (tracker noise; NiTE keeps several bones rigid, the Kinect SDK does not).

### CAD-60 (NiTE)

{_fmt_bones(res['bones']['openni15'], realism)}

### UTKinect (Kinect SDK)

{_fmt_bones(res['bones']['kinect20'], realism)}

![bones openni15]({rel}/bones_openni15.png)
![bones kinect20]({rel}/bones_kinect20.png)

## Jitter spectra while standing still

Amplitude spectral density (Welch, 128-frame segments, linear detrend), geometric mean over
the joints of a group and over the sequences, of the sensor-frame positions and of the
positions relative to the torso. Cells: real / prior / calibrated, mm/sqrt(Hz), averaged
over each band.

{_fmt_spectra(res, realism)}

![spectra]({rel}/spectra_still.png)

## Ranges of the 206 features

Per feature group: the fraction of real frames whose value lies inside the synthetic
1-99 % range (1.0 = the synthetic data span what the real data do), and in brackets the
median |shift| of the synthetic median from the real one, in real inter-quartile ranges.

{_fmt_ranges(res, realism)}

![feature ranges]({rel}/feature_ranges.png)

## Calibrated values in use

```json
{cal_text}
```

Provenance:

```json
{prov}
```
"""
