"""augur: Augur's HMM core and its online API, for Python (docs/python.md).

Offline, over libaugur-core (the same code augurd and the `augur` CLI run):
    model = augur.load("square.json")            # a BehaviorModel, or an HMM for a bare file
    model.score(symbols)                         # log P(O | λ) of one 1-D integer array
    density = augur.load("plugins/models/track_features/rectangle.json")  # a DensityBehaviorModel
    density.score(features)                      # log p(O | λ) of one (T, D) float array
    augur.CategoricalHMM(n_components=3).fit(X, lengths)   # hmmlearn's shape

Online, over the DDS binding:
    with augur.Client(domain=0) as client:
        client.models(); client.agents(); client.query(7)
        for line in client.watch(count=10): ...

The extension module augur._augur holds every algorithm; this package only re-exports it and
adds the hmmlearn-shaped class and the JSON Lines recordings in plain Python.
"""
from ._augur import (
    BaumWelchResult,
    BehaviorModel,
    Client,
    ControlError,
    DensityBaumWelchResult,
    DensityBehaviorModel,
    DensityForwardFilter,
    DensityHMM,
    DensitySelectionCandidate,
    DensitySelectionResult,
    DensityTrainingResult,
    Encoder,
    Error,
    HMM,
    NormalizerBound,
    Recognizer,
    SelectionCandidate,
    SelectionResult,
    TrackFileError,
    TrainingResult,
    Watch,
    baum_welch,
    density_baum_welch,
    encode,
    load,
    loads,
    nonexclusive_likelihood,
    normalizer,
    random_hmm,
    read_track_file,
    select_density_model,
    select_model,
    train,
    train_density,
)
from .hmmlearn_compat import CategoricalHMM
from .recordings import episodes, read_recording, track_samples, write_recording

__all__ = [
    "BaumWelchResult",
    "BehaviorModel",
    "CategoricalHMM",
    "Client",
    "ControlError",
    "DensityBaumWelchResult",
    "DensityBehaviorModel",
    "DensityForwardFilter",
    "DensityHMM",
    "DensitySelectionCandidate",
    "DensitySelectionResult",
    "DensityTrainingResult",
    "Encoder",
    "Error",
    "HMM",
    "NormalizerBound",
    "Recognizer",
    "SelectionCandidate",
    "SelectionResult",
    "TrackFileError",
    "TrainingResult",
    "Watch",
    "baum_welch",
    "density_baum_welch",
    "encode",
    "episodes",
    "load",
    "loads",
    "nonexclusive_likelihood",
    "normalizer",
    "random_hmm",
    "read_recording",
    "read_track_file",
    "select_density_model",
    "select_model",
    "track_samples",
    "train",
    "train_density",
    "write_recording",
]
