"""The per-aircraft state of both envs: arrays as views of one buffer, snapshots, pickling and
the public read-only views."""

from __future__ import annotations

import copy

import numpy as np

from gtm_gym.envs import core
from gtm_gym.envs.layout import CF, G_NAMES, TERM_NAMES
from gtm_gym.envs.setup import Setup
from gtm_gym.envs.views import COMMAND_NAMES, read_only


class PackedState:
    """Per-aircraft arrays as views of one buffer (the compiled step's calling convention).

    ``_X, _U, _A, _A_prev, _EP, _G, _REW, _TERMS`` are views of ``_buf`` (layout
    :func:`core.state_layout`); ``_OBS`` and ``_CODE`` are separate (other dtypes).
    Views do not survive pickling (numpy copies them), so they are rebuilt from the buffer.

    The public read-only views (:mod:`gtm_gym.envs.views`): ``flight``, ``commands``,
    ``reward_terms`` (rows of ``_G``, ``_U``, ``_TERMS``: one for the single env, all for
    the vector env), built once per binding so reading them costs an attribute lookup.
    """

    # block index in core.state_layout of each view (8: scratch, not viewed)
    _VIEWS = {
        "_X": 0,
        "_U": 1,
        "_A": 2,
        "_A_prev": 3,
        "_EP": 4,
        "_G": 5,
        "_REW": 6,
        "_TERMS": 7,
        "_PT": 9,
        "_PAR": 10,
        "_TAB": 11,
        "_HIST": 12,
    }
    _STATE_KEYS = ("X", "U", "A_prev", "EP", "G", "OBS", "PT", "PAR", "TAB", "HIST")
    _SINGLE = False  # the public views show row 0 only
    #: names of the ``flight`` and ``reward_terms`` entries (keys of info["flight"] / ...)
    flight_names = G_NAMES
    reward_term_names = TERM_NAMES

    # set by the env's __init__ (_setup) and by _allocate / _bind (the rest)
    _setup: Setup
    _n_rows: int
    _buf: np.ndarray
    _OBS: np.ndarray
    _CODE: np.ndarray
    _X: np.ndarray
    _U: np.ndarray
    _A: np.ndarray
    _A_prev: np.ndarray
    _EP: np.ndarray
    _G: np.ndarray
    _REW: np.ndarray
    _TERMS: np.ndarray
    _PT: np.ndarray
    _PAR: np.ndarray
    _TAB: np.ndarray
    _HIST: np.ndarray
    _step_args: tuple
    _public: tuple[np.ndarray, ...]

    def _allocate(self, n: int) -> None:
        s = self._setup
        self._n_rows = n
        self._buf = np.zeros(int(core.state_layout(s.si, n)[-1]))
        self._OBS = np.zeros((n, len(s.obs_names)), dtype=np.float32)
        self._CODE = np.zeros(n, dtype=np.int64)
        self._bind()
        # every aircraft flies the nominal parameters and success speed until drawn otherwise
        self._PAR[:] = s.model.par
        self._PT[:, core.PT.SPEED_MIN] = s.cfg_array[CF.S_SPEED]

    def _bind(self) -> None:
        s, n = self._setup, self._n_rows
        o = core.state_layout(s.si, n)
        for name, k in self._VIEWS.items():
            block = self._buf[o[k] : o[k + 1]]
            setattr(self, name, block if name == "_REW" else block.reshape(n, -1))
        self._step_args = (s.si, s.sf, self._buf, self._OBS, self._CODE)
        rows = 0 if self._SINGLE else slice(None)
        self._public = tuple(read_only(a[rows]) for a in (self._G, self._U, self._TERMS, self._X))

    # attributes a failed reset or set_state must leave as they were (those present)
    _SNAPSHOT_ATTRS = (
        "_sampler",
        "_scenario_name",
        "_curriculum",
        "_ic",
        "_ics",
        "_needs_reset",
        "_started",
        "_rngs",
        "_np_random",
        "_np_random_seed",
        "_prng",
        "_prngs",
        "_perturbation",
        "_pinfo",
        "_ended",
        "_any_ended",
    )

    def _snapshot(self) -> tuple:
        """Everything a reset or set_state changes: the buffer (aircraft, episode, the
        perturbation rows: drawn parameters, turbulence filters, noise generator, tables,
        observation ring), observations, codes, attributes and every generator's state."""
        attrs = {k: copy.copy(self.__dict__[k]) for k in self._SNAPSHOT_ATTRS if k in self.__dict__}
        gens = [
            attrs.get("_np_random"),
            attrs.get("_prng"),
            *(attrs.get("_rngs") or ()),
            *(attrs.get("_prngs") or ()),
        ]
        states = [(g, copy.deepcopy(g.bit_generator.state)) for g in gens if g is not None]
        return self._buf.copy(), self._OBS.copy(), self._CODE.copy(), attrs, states

    def _restore(self, snap: tuple) -> None:
        buf, obs, code, attrs, states = snap
        self._buf[...] = buf
        self._OBS[...] = obs
        self._CODE[...] = code
        self.__dict__.update(attrs)
        for g, state in states:
            g.bit_generator.state = state

    def _observe(self, rows: np.ndarray, codes: np.ndarray) -> None:
        """Flight quantities, observations and episode start of ``rows``; outcomes -> codes."""
        s = self._setup
        core.observe(s.si, s.sf, self._buf, self._OBS, rows, True, codes)

    # ------------------------------------------------------- public read-only views
    @property
    def flight(self) -> np.ndarray:
        """The current flight quantities (SI units, rad), indexed by :class:`layout.G`.

        A live read-only view: ``(G.N,)`` for the single env, ``(num_envs, G.N)`` for
        the vector env; entry names in ``flight_names``.
        """
        return self._public[0]

    @property
    def commands(self) -> np.ndarray:
        """The current commands after the action map (rad, thrust N); names in
        ``command_names``. A live read-only view (one row, or one per env)."""
        return self._public[1]

    @property
    def reward_terms(self) -> np.ndarray:
        """The last step's reward terms (zero after a reset); names in
        ``reward_term_names``. A live read-only view (one row, or one per env)."""
        return self._public[2]

    @property
    def model_state(self) -> np.ndarray:
        """The integrator's state, indexed by :class:`~gtm_gym.dynamics.FS` (6-DoF) or
        :class:`~gtm_gym.dynamics.LS` (longitudinal): the state the compiled step advances.
        A live read-only view (one row, or one per env)."""
        return self._public[3]

    @property
    def setup(self) -> Setup:
        """The env's resolved arguments, model, limits and kernel constants (read it, do not
        change it: the compiled step holds copies)."""
        return self._setup

    @property
    def command_names(self) -> tuple[str, ...]:
        """Names (with units) of the ``commands`` entries."""
        return COMMAND_NAMES[self._setup.variant]

    @property
    def max_steps(self) -> int:
        """Agent steps after which an episode is truncated."""
        return self._setup.max_steps

    def __getstate__(self) -> dict:
        state = self.__dict__.copy()
        for key in (*self._VIEWS, "_step_args", "_public", "_A0", "_G0", "_TERMS0"):
            state.pop(key, None)
        return state

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state)
        self._bind()
