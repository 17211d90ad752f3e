"""hmmlearn_compat.py: CategoricalHMM, an hmmlearn-shaped class over augur.HMM.

An hmmlearn user switches by changing the import:
    from augur import CategoricalHMM        # was: from hmmlearn.hmm import CategoricalHMM
X is an (n_samples, 1) (or 1-D) integer array of concatenated sequences and lengths their
lengths, as in hmmlearn. Every computation is the core's (augur.HMM, augur.baum_welch); this
class only converts shapes and names. The differences are listed in docs/python.md.
"""
import types

import numpy as np

from ._augur import HMM, baum_welch, random_hmm

__all__ = ["CategoricalHMM"]


def _symbols(X):
    """X as a 1-D integer array (a view when it already is one)."""
    X = np.asarray(X)
    if X.ndim == 2 and X.shape[1] == 1:
        X = X[:, 0]
    if X.ndim != 1:
        raise ValueError(f"expected X of shape (n_samples, 1), found {X.shape}")
    if X.size and X.dtype.kind not in "iu":
        raise ValueError(f"expected integer symbols, found dtype {X.dtype}")
    return X


def _lengths(X, lengths):
    return np.array([len(X)] if lengths is None else lengths, dtype=np.int64)


def _seed(random_state):
    """A 64-bit seed for the core from hmmlearn's random_state (None, an int or a RandomState)."""
    if random_state is None:
        return int(np.random.default_rng().integers(0, 2**63))
    if isinstance(random_state, (int, np.integer)):
        return int(random_state)
    return int(random_state.randint(0, 2**31 - 1))


def _pseudocount(prior, name):
    """hmmlearn's Dirichlet concentration as the core's pseudocount (the MAP estimate under a
    Dirichlet(c + 1) prior adds c to every count)."""
    prior = float(prior)
    if prior < 1.0:
        raise ValueError(f"{name} = {prior}: Augur's estimates need a concentration >= 1 "
                         "(a pseudocount of prior - 1 >= 0)")
    return prior - 1.0


class CategoricalHMM:
    """A discrete HMM with hmmlearn's CategoricalHMM interface.

    Parameters as in hmmlearn: n_components, startprob_prior / transmat_prior /
    emissionprob_prior (scalar Dirichlet concentrations, >= 1), n_features (default: the
    largest symbol in the first fit + 1), algorithm ("viterbi" or "map"), random_state, n_iter,
    tol, params and init_params (letters s, t, e). threads is Augur's: Baum-Welch worker threads.
    Fitted attributes: startprob_, transmat_, emissionprob_, monitor_ (history, iter,
    converged).
    """

    def __init__(self, n_components=1, startprob_prior=1.0, transmat_prior=1.0,
                 emissionprob_prior=1.0, n_features=None, algorithm="viterbi", random_state=None,
                 n_iter=10, tol=1e-2, verbose=False, params="ste", init_params="ste", threads=1):
        self.n_components = n_components
        self.startprob_prior = startprob_prior
        self.transmat_prior = transmat_prior
        self.emissionprob_prior = emissionprob_prior
        self.n_features = n_features
        self.algorithm = algorithm
        self.random_state = random_state
        self.n_iter = n_iter
        self.tol = tol
        self.verbose = verbose
        self.params = params
        self.init_params = init_params
        self.threads = threads

    # --- the core model -------------------------------------------------------------------
    def to_hmm(self):
        """The current parameters as an augur.HMM (validated: rows must sum to 1)."""
        for name in ("startprob_", "transmat_", "emissionprob_"):
            if not hasattr(self, name):
                raise AttributeError(f"{name} is not set: call fit() or set it first")
        return HMM(self.startprob_, self.transmat_, self.emissionprob_)

    def _set_from(self, hmm):
        self.startprob_ = np.array(hmm.pi)
        self.transmat_ = np.array(hmm.A)
        self.emissionprob_ = np.array(hmm.B)
        self.n_features = hmm.num_symbols

    def _initialise(self, X):
        if self.n_features is None:
            self.n_features = int(X.max()) + 1 if X.size else 1
        start = random_hmm(self.n_components, self.n_features, _seed(self.random_state))
        if "s" in self.init_params or not hasattr(self, "startprob_"):
            self.startprob_ = np.array(start.pi)
        if "t" in self.init_params or not hasattr(self, "transmat_"):
            self.transmat_ = np.array(start.A)
        if "e" in self.init_params or not hasattr(self, "emissionprob_"):
            self.emissionprob_ = np.array(start.B)

    # --- hmmlearn's methods ---------------------------------------------------------------
    def fit(self, X, lengths=None):
        """Baum-Welch from init_params' random start (or the parameters set): at most n_iter
        iterations, re-estimating only the matrices named in params. Returns self."""
        X = _symbols(X)
        lengths = _lengths(X, lengths)
        self._initialise(X)
        initial = self.to_hmm()
        # hmmlearn stops when log L gains less than tol; the core compares the gain with
        # tolerance * max(|L_{k-1}|, 1), so tol is divided by the starting max(|L_0|, 1).
        start_loglik = float(np.sum(initial.score_many(X, lengths)))
        scale = max(abs(start_loglik), 1.0) if np.isfinite(start_loglik) else 1.0
        frozen = [name for letter, name in (("s", "pi"), ("t", "A"), ("e", "B"))
                  if letter not in self.params]
        result = baum_welch(
            initial, X, lengths, max_iterations=self.n_iter, tolerance=self.tol / scale,
            pi_pseudocount=_pseudocount(self.startprob_prior, "startprob_prior"),
            A_pseudocount=_pseudocount(self.transmat_prior, "transmat_prior"),
            B_pseudocount=_pseudocount(self.emissionprob_prior, "emissionprob_prior"),
            freeze=frozen, threads=self.threads,
            on_iteration=(lambda k, loglik: print(f"{k:10d} {loglik:16.8f}"))
            if self.verbose else None)
        self._set_from(result.model)
        self.monitor_ = types.SimpleNamespace(history=list(result.loglik_history),
                                              iter=result.iterations, converged=result.converged)
        return self

    def score(self, X, lengths=None):
        """log P(X) summed over the sequences."""
        X = _symbols(X)
        return float(np.sum(self.to_hmm().score_many(X, _lengths(X, lengths), self.threads)))

    def _per_sequence(self, X, lengths):
        X = _symbols(X)
        bounds = np.cumsum(np.concatenate([[0], _lengths(X, lengths)]))
        return [X[begin:end] for begin, end in zip(bounds[:-1], bounds[1:])]

    def score_samples(self, X, lengths=None):
        """(log P(X), posteriors): posteriors is (n_samples, n_components), γ of each sample."""
        hmm = self.to_hmm()
        total, gammas = 0.0, []
        for sequence in self._per_sequence(X, lengths):
            log_p, gamma = hmm.score_samples(sequence)
            total += log_p
            gammas.append(gamma)
        return total, np.concatenate(gammas) if gammas else np.zeros((0, self.n_components))

    def predict_proba(self, X, lengths=None):
        """The posteriors γ of score_samples."""
        return self.score_samples(X, lengths)[1]

    def decode(self, X, lengths=None, algorithm=None):
        """(log P, states): with "viterbi", log P(X, Q*) and the Viterbi paths; with "map",
        log P(X) and each sample's most probable state."""
        algorithm = algorithm or self.algorithm
        hmm = self.to_hmm()
        total, paths = 0.0, []
        for sequence in self._per_sequence(X, lengths):
            if algorithm == "viterbi":
                log_p, path = hmm.viterbi(sequence)
            elif algorithm == "map":
                log_p, path = hmm.score(sequence), hmm.posterior_decode(sequence)
            else:
                raise ValueError(f"algorithm '{algorithm}' is not 'viterbi' or 'map'")
            total += log_p
            paths.append(path)
        return total, np.concatenate(paths) if paths else np.zeros(0, dtype=np.int32)

    def predict(self, X, lengths=None):
        """The state of each sample, by decode()."""
        return self.decode(X, lengths)[1]

    def sample(self, n_samples=1, random_state=None):
        """(X, states): n_samples symbols as an (n_samples, 1) array and their states, seeded by
        random_state (default: the model's)."""
        seed = _seed(random_state if random_state is not None else self.random_state)
        symbols, states = self.to_hmm().sample(1, n_samples, seed)
        return symbols.reshape(-1, 1), states.reshape(-1)

    def _free_parameters(self):
        return self.to_hmm().free_parameters

    def aic(self, X, lengths=None):
        """Akaike information criterion: -2 log P(X) + 2 p (p: free parameters)."""
        return -2.0 * self.score(X, lengths) + 2.0 * self._free_parameters()

    def bic(self, X, lengths=None):
        """Bayesian information criterion: -2 log P(X) + p ln(n_samples)."""
        n_samples = len(_symbols(X))
        return -2.0 * self.score(X, lengths) + self._free_parameters() * np.log(n_samples)
