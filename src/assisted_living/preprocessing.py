"""Feature pre-processing of the thesis (section 3.2.1): moving average and min-max scaling.

``moving_average`` (eq. 3.8) is for offline data only (the thesis found it hurts in real
time, where the future frames are not available): apply it to each sequence's feature
matrix separately, never across the boundary of two sequences, and fit nothing on it.
``MinMaxNormalizer`` (eq. 3.9) is fitted on the training features and then applied
unchanged to test and online features.
"""
import numpy as np

from .params import check_number


def moving_average(features, span: int = 11) -> np.ndarray:
    """Centred moving average of each column over ``span`` frames, eq. 3.8.

    ``y_s(i) = (y(i-N) + ... + y(i+N)) / (2N+1)`` with ``span = 2N + 1`` (thesis: N = 5,
    span 11). ``features`` is (T, F) for one sequence (a 1-D array is one column).

    Edges: where fewer than N frames exist on one side, the window shrinks symmetrically
    to the frames available on both sides, ``n_i = min(N, i, T-1-i)``, as MATLAB's
    ``smooth`` does: the first and last frames are kept as they are, the second and
    second-to-last are averages of 3 frames, and so on. So the filter never invents values
    beyond the sequence and never shifts it in time. ``span`` must be a positive odd
    integer; ``span=1`` returns a copy.
    """
    if isinstance(span, bool) or int(span) != span or span < 1 or span % 2 == 0:
        raise ValueError(f"span must be a positive odd integer, got {span!r}")
    x = np.asarray(features, dtype=float)
    one_d = x.ndim == 1
    if one_d:
        x = x[:, None]
    if x.ndim != 2:
        raise ValueError(f"features must be (T, F), got shape {x.shape}")
    n_frames = x.shape[0]
    half = int(span) // 2
    if n_frames == 0 or half == 0:
        out = x.copy()
    else:
        i = np.arange(n_frames)
        reach = np.minimum(np.minimum(half, i), n_frames - 1 - i)
        csum = np.concatenate([np.zeros((1, x.shape[1])), np.cumsum(x, axis=0)])
        out = (csum[i + reach + 1] - csum[i - reach]) / (2 * reach + 1)[:, None]
    return out[:, 0] if one_d else out


class MinMaxNormalizer:
    """Min-max scaling with the training set's per-feature minimum and maximum, eq. 3.9.

    ``fit(X_train)`` stores ``min_`` and ``max_`` (per column); ``transform(X)`` returns
    ``(X - min_) / (max_ - min_)``.

    - Values outside the training range: with ``clip=True`` (default) they are clipped to
      [0, 1], so a test or online frame never lies further out than the most extreme
      training frame. This bounds the distances kNN sees and keeps Gaussian naive Bayes
      away from absurd tail likelihoods for one wild joint; ``clip=False`` gives the plain
      eq. 3.9 (values may leave [0, 1]).
    - Constant features (``max_ - min_ <= constant_tol``, e.g. the torso's own speed in
      the 20-joint set) carry no training information: they map to 0 for every input.

    ``fit`` refuses non-finite values; ``transform`` refuses them too (the feature
    extractor never produces them, so one would be a bug upstream).
    """

    def __init__(self, clip: bool = True, constant_tol: float = 1e-12):
        self.clip = clip
        self.constant_tol = constant_tol

    def fit(self, features, y=None) -> "MinMaxNormalizer":
        x = _as_matrix(features, "fit")
        if x.shape[0] == 0:
            raise ValueError("cannot fit MinMaxNormalizer on zero rows")
        self.min_ = x.min(axis=0)
        self.max_ = x.max(axis=0)
        self._finish()
        return self

    @classmethod
    def from_arrays(cls, min_, max_, clip: bool = True,
                    constant_tol: float = 1e-12) -> "MinMaxNormalizer":
        """A fitted normaliser from saved ``min_`` and ``max_`` (model persistence)."""
        norm = cls(clip=clip, constant_tol=constant_tol)
        norm.min_ = np.asarray(min_, dtype=float).copy()
        norm.max_ = np.asarray(max_, dtype=float).copy()
        if norm.min_.ndim != 1 or norm.min_.shape != norm.max_.shape:
            raise ValueError("min_ and max_ must be 1-D arrays of the same length")
        if not (np.isfinite(norm.min_).all() and np.isfinite(norm.max_).all()) \
                or (norm.max_ < norm.min_).any():
            raise ValueError("min_ and max_ must be finite with max_ >= min_")
        norm._finish()
        return norm

    def _finish(self):
        spread = self.max_ - self.min_
        self.constant_ = spread <= self.constant_tol
        self.scale_ = np.where(self.constant_, 1.0, spread)
        self.n_features_in_ = self.min_.shape[0]

    def transform(self, features) -> np.ndarray:
        """(N, F) or (F,) scaled features (the same shape as given)."""
        if not hasattr(self, "min_"):
            raise RuntimeError("MinMaxNormalizer is not fitted")
        x = np.asarray(features, dtype=float)
        one_row = x.ndim == 1
        x = _as_matrix(x[None] if one_row else x, "transform")
        if x.shape[1] != self.n_features_in_:
            raise ValueError(f"expected {self.n_features_in_} features, got {x.shape[1]}")
        out = (x - self.min_) / self.scale_
        if self.clip:
            out = np.clip(out, 0.0, 1.0)
        out[:, self.constant_] = 0.0
        return out[0] if one_row else out

    def fit_transform(self, features, y=None) -> np.ndarray:
        return self.fit(features).transform(features)


def _as_matrix(features, what: str) -> np.ndarray:
    x = np.asarray(features, dtype=float)
    if x.ndim != 2:
        raise ValueError(f"{what}: features must be (N, F), got shape {x.shape}")
    if not np.isfinite(x).all():
        bad = np.argwhere(~np.isfinite(x))[0]
        raise ValueError(f"{what}: non-finite feature at row {bad[0]}, column {bad[1]}")
    return x


def stream_break(previous_time, time, max_gap_s: float, repeated_breaks: bool = False):
    """Whether a stream breaks between two frames stamped ``previous_time`` and ``time``
    (numbers, or arrays elementwise): time going backwards (or standing still, with
    ``repeated_breaks``) or a gap above ``max_gap_s``. The one test of a stream break: the
    decision rule, StreamingRecognizer, the offline stream and resampling all use it."""
    step = np.asarray(time, dtype=float) - np.asarray(previous_time, dtype=float)
    backwards = step <= 0 if repeated_breaks else step < 0
    return backwards | (step > max_gap_s)


def stream_breaks(times, max_gap_s: float, repeated_breaks: bool = False):
    """[start, end) frame ranges between the stream breaks of ``times`` (:func:`stream_break`)."""
    times = np.asarray(times, dtype=float)
    cuts = np.flatnonzero(stream_break(times[:-1], times[1:], max_gap_s, repeated_breaks)) + 1
    bounds = np.concatenate([[0], cuts, [len(times)]]).astype(int)
    return list(zip(bounds[:-1], bounds[1:]))


def resample(seq, rate_hz: float, max_gap_s: float):
    """``seq`` at a steady ``rate_hz``: joints linearly interpolated between neighbouring
    frames (a joint is valid where both neighbours are), labels from the nearer frame.

    For recordings at another or an irregular skeleton rate (UTKinect: 10-15 Hz with
    dropped frames), so that temporal features spanning ``t_w`` *frames* span the time
    they were trained on. Gaps longer than ``max_gap_s`` (and time going backwards) are
    kept as breaks, not bridged. Returns a new Sequence with ``rate_hz`` set.
    """
    import dataclasses
    check_number("rate_hz", rate_hz, minimum=0, strict=True)
    check_number("max_gap_s", max_gap_s, minimum=0, strict=True)
    times = np.asarray(seq.times, dtype=float)
    if len(times) < 2:
        return dataclasses.replace(seq, rate_hz=float(rate_hz))
    lower, upper, weight, out_times = [], [], [], []
    for a, b in stream_breaks(times, max_gap_s, repeated_breaks=True):
        t_new = times[a] + np.arange(int(np.floor((times[b - 1] - times[a]) * rate_hz + 1e-9)) + 1) / rate_hz
        i = np.clip(np.searchsorted(times[a:b], t_new, side="right") - 1, 0, b - a - 1) + a
        j = np.minimum(i + 1, b - 1)
        span = times[j] - times[i]
        w = np.where(span > 0, (t_new - times[i]) / np.where(span > 0, span, 1.0), 0.0)
        lower.append(i), upper.append(j), weight.append(w), out_times.append(t_new)
    i, j, w = np.concatenate(lower), np.concatenate(upper), np.concatenate(weight)[:, None, None]

    def mix(arr):
        return (1.0 - w) * arr[i] + w * arr[j]

    valid = seq.valid[i] & seq.valid[j]
    positions = np.where(valid[..., None], mix(seq.positions), 0.0)
    positions_torso = np.where(valid[..., None], mix(seq.positions_torso), 0.0)
    labels = np.where(w[:, 0, 0] < 0.5, seq.labels[i], seq.labels[j])
    return dataclasses.replace(seq, positions=positions, positions_torso=positions_torso,
                               valid=valid, times=np.concatenate(out_times),
                               labels=np.asarray(labels, dtype=object), rate_hz=float(rate_hz))


def to_rate(seqs, rate_hz: float, max_gap_s: float) -> list:
    """Sequences recorded at another skeleton rate (more than 5 % off) resampled to
    ``rate_hz`` (:func:`resample`), the others unchanged."""
    return [resample(s, rate_hz, max_gap_s) if abs(s.rate_hz - rate_hz) > 0.05 * rate_hz else s
            for s in seqs]
