"""The interactive evolution run: ask for the population, tell it what you like (paper 3.2).

`Evolution` is the one stateful shell around the pure operators of `humevo.operators`: it
holds the history of every generation, the random state and the run's body `Model`, and
optionally a session file (`humevo.session`) that it saves after every change. With
guidance above 0 it lets the learned preference model (`humevo.preference`) choose the
figures shown from an oversampled brood.
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence

import numpy as np

from humevo import preference as _preference
from humevo import session as _session
from humevo.genes import GENE_INDEX, as_genome
from humevo.locking import UNCHECKED
from humevo.model import PROTOTYPES, Model, load_model, resolve_model

# The operators, Settings and Record are imported here as well, so that the names the
# notebooks teach (``from humevo.evolution import breed, Settings``) keep working.
from humevo.operators import breed, crossover, initial_population, mutate
from humevo.session import KINDS, Record
from humevo.settings import Settings
from humevo.validation import check_float, check_instance, check_int, check_selection

__all__ = [
    "Evolution",
    "KINDS",
    "Record",
    "Settings",
    "breed",
    "crossover",
    "initial_population",
    "mutate",
]


def _next_generation(pop, sel, rej, settings: Settings, rng, earlier, model: Model):
    """Breed as the GA does or, with guidance, oversample and let the preference model pick.

    ``earlier`` holds the pairwise differences of the earlier selections (oldest first,
    `humevo.preference.pairs`); the model is fitted on them plus this selection. With
    guidance 0 this is `humevo.operators.breed` exactly: no extra random draws, no model.
    """
    if settings.guidance == 0.0:
        return breed(pop, sel, settings=settings, rng=rng, rejected=rej, model=model)
    taste = _preference.fit_pairs(
        [*earlier, _preference.pairs(pop, sel, rej, model=model)], model=model
    )
    n = settings.population
    candidates, parents, mutated = breed(pop, sel, settings=settings, rng=rng, rejected=rej,
                                         size=n * settings.oversample, model=model)
    keep = min(len(sel), n) if settings.elitism else 0
    chosen = _preference.propose(candidates, taste, population=n,
                                 guidance=settings.guidance, rng=rng, keep=keep)
    return candidates[chosen], [parents[i] for i in chosen], mutated[chosen]


class Evolution:
    """An interactive evolution run: ask for the population, tell it what you like.

    Parameters
    ----------
    settings : Settings or None
        Initial settings (default ``Settings()``).
    seed : int, numpy.random.Generator or None
        Seed or generator (SPEC 7); the same seed and the same calls give the same run.
    path : str, os.PathLike or None
        Session file. With ``autosave`` the run is saved there now and after every
        `tell`, `edit`, `back`, `new_population` and `update_settings`.
    autosave : bool
        Save to ``path`` after every change.
    overwrite : bool
        Allow a new run to replace an existing file at ``path``; without it that is a
        ``FileExistsError`` (use `Evolution.open` or `Evolution.load` to continue one).
    history : sequence of Record, optional
        Continue this history instead of drawing an initial population (loading a session
        does this). ``seed`` should then be the run's saved generator, so the run goes on
        draw for draw; nothing is written now.
    generation : int, optional
        With ``history``: index of the current generation (default the last).
    model : Model or None
        The body model (default: the shipped prototype ``prototype``): the preference
        model's visual coordinates and the likeness to rejected figures are measured on
        its bodies. The session file records its name (``model.name``), not its data.
    prototype : str or None
        One of `humevo.PROTOTYPES` (default: the default prototype); not with ``model``.

    Examples
    --------
    >>> run = Evolution(settings=Settings(population=8), seed=1)
    >>> population = run.ask()            # (8, 96)
    >>> population = run.tell([0, 3])     # breed from figures 0 and 3
    >>> run.generation
    1
    """

    def __init__(self, settings: Settings | None = None, seed=None, path=None,
                 autosave: bool = True, *, overwrite: bool = False,
                 history: Sequence[Record] | None = None, generation: int | None = None,
                 model: Model | None = None, prototype: str | None = None):
        settings = check_instance(Settings() if settings is None else settings,
                                  "settings", Settings)
        if model is not None:
            check_instance(model, "model", Model, "humevo.Model or None")
        self.model = resolve_model(model, prototype)
        self._settings = settings
        self._rng = np.random.default_rng(seed)
        self.path = None if path is None else os.fspath(path)
        self.autosave = bool(autosave)
        self._preference_cache = None  # (history length, Preference)
        # The revision of the session file as this run last read or wrote it, and the
        # state that file holds: an autosave that is refused puts the run back there.
        self._revision = UNCHECKED if overwrite or history is not None else None
        self._saved = None
        if history is not None:
            last = len(history) - 1
            records = _session.check_history(history, last if generation is None else generation)
            self._history: list[Record] = list(records)
            self._current = last if generation is None else int(generation)
            return
        if generation is not None:
            raise TypeError("generation is given only with history")
        state = self._rng.bit_generator.state
        genomes = initial_population(
            settings.population, deviation=settings.deviation,
            layer_weights=settings.layer_weights, rng=self._rng,
        )
        self._history = [_session.make_record(genomes, "initial", settings, rng_state=state)]
        self._current = 0
        if self.path is not None and self.autosave:
            try:
                self.save()  # under the session lock: a file made meanwhile is kept
            except FileExistsError:
                raise FileExistsError(
                    f"session file {self.path} already exists; use Evolution.open() to "
                    "continue it or pass overwrite=True to replace it"
                ) from None

    @classmethod
    def open(cls, path, *, settings: Settings | None = None, seed=None,
             autosave: bool = True, model: Model | None = None,
             prototype: str | None = None) -> Evolution:
        """Continue the session saved at ``path``, or start one there if there is none.

        Re-running ``Evolution.open("my.json")`` after a crashed or restarted kernel picks
        up exactly where the last change left off.

        Parameters
        ----------
        path : str or os.PathLike
            Session file; with ``autosave``, saved after every change.
        settings, seed :
            Used only when a new session is started (an existing one keeps its own).
        autosave : bool
        model : Model or None
            The body model of the run (see `Evolution`).
        prototype : str or None
            Used only when a new session is started (an existing one keeps its own).
        """
        if os.path.exists(path):
            return cls.load(path, autosave=autosave, model=model)
        return cls(settings=settings, seed=seed, path=path, autosave=autosave, model=model,
                   prototype=prototype)

    # ------------------------------------------------------------------ reading

    def ask(self) -> np.ndarray:
        """The current population, shape (N, 96), float64 (a writable copy)."""
        return self._history[self._current].genomes.copy()

    @property
    def generation(self) -> int:
        """Index in `history` of the current generation."""
        return self._current

    @property
    def prototype(self) -> str:
        """Name of the run's body prototype (``model.name``), recorded in the session."""
        return self.model.name

    @property
    def current(self) -> Record:
        """The current history record."""
        return self._history[self._current]

    @property
    def history(self) -> list[Record]:
        """Every record so far, in the order made (a new list; records are immutable)."""
        return list(self._history)

    @property
    def settings(self) -> Settings:
        """Settings the next `tell` or `new_population` will use."""
        return self._settings

    @property
    def parents(self) -> tuple[tuple[int, ...], ...]:
        """For each current figure, indices of its parents in the parent generation."""
        return self._history[self._current].parents

    def children_of(self, generation: int) -> list[int]:
        """Indices of the records made from ``generation`` (its branches)."""
        generation = self._generation_index(generation)
        return [i for i, r in enumerate(self._history) if r.parent_generation == generation]

    # ------------------------------------------------------------------ changing

    def update_settings(self, **changes) -> Settings:
        """Change settings for the following generations; returns the new settings."""
        self._settings = self._settings.replace(**changes)
        self._autosave()
        return self._settings

    def tell(self, selected, rejected=(), **overrides) -> np.ndarray:
        """Breed the next generation from the selected figures and make it current.

        Parameters
        ----------
        selected : sequence of int
            Indices into the current population; at least one.
        rejected : sequence of int
            Indices of figures never to mate; disjoint from ``selected``.
        **overrides
            `Settings` fields to change for this and later generations.

        Returns
        -------
        population : ndarray of shape (N, 96)
            The new current population (a copy).
        """
        settings = self._settings.replace(**overrides) if overrides else self._settings
        pop = self._history[self._current].genomes
        sel, rej = check_selection(selected, rejected, pop.shape[0])
        state = self._rng.bit_generator.state
        genomes, parents, mutated = _next_generation(
            pop, sel, rej, settings, self._rng, self._pairs(len(self._history), settings),
            self.model,
        )
        self._settings = settings
        self._append(_session.make_record(
            genomes, "bred", settings, parent_generation=self._current, selected=sel,
            rejected=rej, parents=parents, mutated=mutated, rng_state=state,
        ))
        return self.ask()

    def back(self, generation: int | None = None) -> np.ndarray:
        """Make an earlier generation current; the next `tell` branches from it.

        Parameters
        ----------
        generation : int or None
            Index into `history`; default the parent of the current generation.

        Returns
        -------
        population : ndarray of shape (N, 96)
        """
        if generation is None:
            generation = self._history[self._current].parent_generation
            if generation is None:
                raise ValueError("generation 0 is the first generation; there is none before it")
        self._current = self._generation_index(generation)
        self._autosave()
        return self.ask()

    def edit(self, index: int, genome) -> np.ndarray:
        """Replace one figure's genes by hand, recorded as a new ``"edit"`` generation.

        Parameters
        ----------
        index : int
            Figure index in the current population.
        genome : ndarray of shape (96,) or mapping {gene name: allele}
            The new genes; a mapping changes only the named genes of the figure.

        Returns
        -------
        population : ndarray of shape (N, 96)
        """
        pop = self._history[self._current].genomes
        index = check_int(index, "index", lo=0, hi=pop.shape[0] - 1)
        if isinstance(genome, Mapping):
            new = pop[index].copy()
            for name, value in genome.items():
                if name not in GENE_INDEX:
                    raise ValueError(f"unknown gene name {name!r}; see humevo.genes.GENE_NAMES")
                new[GENE_INDEX[name]] = check_float(value, f"genome[{name!r}]", hi=1.0)
        else:
            new = as_genome(genome)
        genomes = pop.copy()
        genomes[index] = new
        mutated = np.zeros(genomes.shape, dtype=bool)
        mutated[index] = genomes[index] != pop[index]
        self._append(_session.make_record(
            genomes, "edit", self._settings, parent_generation=self._current,
            parents=[(i,) for i in range(pop.shape[0])], mutated=mutated,
            rng_state=self._rng.bit_generator.state,
        ))
        return self.ask()

    def new_population(self, **overrides) -> np.ndarray:
        """Draw a fresh random population (recorded as ``"new"``) and make it current.

        Parameters
        ----------
        **overrides
            `Settings` fields to change for this and later generations.
        """
        settings = self._settings.replace(**overrides) if overrides else self._settings
        state = self._rng.bit_generator.state
        genomes = initial_population(
            settings.population, deviation=settings.deviation,
            layer_weights=settings.layer_weights, rng=self._rng,
        )
        self._settings = settings
        self._append(_session.make_record(
            genomes, "new", settings, parent_generation=self._current, rng_state=state
        ))
        return self.ask()

    def replay(self, generation: int) -> np.ndarray:
        """Recompute a generation from its recorded parent, selection, settings and RNG state.

        Returns the genomes, shape (N, 96); for an ``"edit"`` record, the stored ones. A
        check that the history is self-consistent; the run itself is unchanged.
        """
        index = self._generation_index(generation)
        record = self._history[index]
        rng = _session.generator_from_state(record.rng_state)
        s = record.settings
        if record.kind in ("initial", "new"):
            return initial_population(
                s.population, deviation=s.deviation, layer_weights=s.layer_weights, rng=rng
            )
        if record.kind == "bred":
            pop = self._history[record.parent_generation].genomes
            return _next_generation(
                pop, record.selected, record.rejected, s, rng, self._pairs(index, s),
                self.model,
            )[0]
        return record.genomes.copy()

    # ------------------------------------------------------------------ taste

    def preference(self) -> _preference.Preference:
        """The preference model fitted on every selection in the history, oldest first.

        Every ``"bred"`` record counts, on every branch: its selected figures are preferred
        to the unmarked ones and those to the rejected ones (see `humevo.preference.fit`).
        """
        # The history only grows, so the model depends on its length alone; the widget
        # asks for explanations after every change and should not refit each time.
        n = len(self._history)
        if self._preference_cache is None or self._preference_cache[0] != n:
            taste = _preference.fit_pairs(self._pairs(n), model=self.model)
            self._preference_cache = (n, taste)
        return self._preference_cache[1]

    def explain(self, top: int = 5) -> _preference.Explanation:
        """The genes the person seems to be steering, strongest first.

        Returns a `humevo.preference.Explanation`; ``str()`` of it reads like
        ``"taller, heavier, wider hips"``.
        """
        return _preference.explain(self.preference(), top=top)

    def _pairs(self, end: int, settings: Settings | None = None) -> list[np.ndarray]:
        """Pairwise differences of each ``"bred"`` record in ``history[:end]``, oldest first.

        Empty when ``settings`` say the plain GA breeds (it needs no model).
        """
        if settings is not None and settings.guidance == 0.0:
            return []
        return [
            _preference.pairs(self._history[r.parent_generation].genomes, r.selected,
                              r.rejected, model=self.model)
            for r in self._history[:end] if r.kind == "bred"
        ]

    # ------------------------------------------------------------------ sessions

    def to_dict(self) -> dict:
        """The whole run as a JSON-able session object (see `humevo.session`)."""
        return _session.session_to_dict(_session.SessionState(
            settings=self._settings, rng=self._rng, history=tuple(self._history),
            generation=self._current, prototype=self.model.name,
        ))

    @classmethod
    def from_dict(cls, data, *, path=None, autosave: bool = True,
                  model: Model | None = None) -> Evolution:
        """Rebuild a run from `to_dict` output; malformed data is a ``ValueError``.

        Parameters
        ----------
        data : dict
            A session object.
        path : str, os.PathLike or None
            Session file for later autosaves (nothing is written now).
        autosave : bool
        model : Model or None
            The body model of the run (default: the shipped prototype the session
            records).
        """
        state = _session.session_from_dict(data)
        if model is None:
            if state.prototype not in PROTOTYPES:
                raise ValueError(f"the session was made with prototype {state.prototype!r}, "
                                 f"not one of {PROTOTYPES}: pass its model=")
            model = load_model(state.prototype)
        return cls(settings=state.settings, seed=state.rng, path=path, autosave=autosave,
                   history=state.history, generation=state.generation, model=model)

    def save(self, path=None) -> None:
        """Save the run atomically to ``path`` (default: the run's own path).

        Saving to the run's own path refuses to replace a file that another process changed
        since this run read or last wrote it: that is a
        `humevo.locking.SessionChangedError` and the file is left as it is (load it again,
        or save this run to another path). A symlinked path is written through.
        """
        target = self.path if path is None else path
        if target is None:
            raise ValueError("save() needs a path: pass one, or create the run with path=")
        own = self.path is not None and os.path.realpath(target) == os.path.realpath(self.path)
        revision = _session.write_session(target, self.to_dict(),
                                          expected=self._revision if own else UNCHECKED)
        if own:
            self._revision = revision
            self._mark_saved()

    @classmethod
    def load(cls, path, *, autosave: bool = True, model: Model | None = None) -> Evolution:
        """Load a saved run; later changes autosave back to ``path``.

        Raises ``ValueError`` for a truncated file, one from a newer version, or one that
        is not a session; the file is never changed by loading. If another process changes
        the file afterwards, the next autosave is refused (see `save`).
        """
        data, revision = _session.read_session_revision(path)
        try:
            run = cls.from_dict(data, path=path, autosave=autosave, model=model)
        except ValueError as exc:
            raise ValueError(f"{os.fspath(path)}: {exc}") from None
        run._revision = revision
        run._mark_saved()
        return run

    # ------------------------------------------------------------------ internals

    def _generation_index(self, generation) -> int:
        return check_int(generation, "generation", lo=0, hi=len(self._history) - 1)

    def _append(self, record: Record) -> None:
        self._history.append(record)
        self._current = len(self._history) - 1
        self._autosave()

    def _autosave(self) -> None:
        if self.autosave and self.path is not None:
            try:
                self.save()
            except BaseException:
                self._restore_saved()  # the change did not reach the file: undo it here too
                raise

    def _mark_saved(self) -> None:
        self._saved = (len(self._history), self._current, self._settings,
                       self._rng.bit_generator.state)

    def _restore_saved(self) -> None:
        if self._saved is None:
            return
        length, self._current, self._settings, state = self._saved
        del self._history[length:]
        self._rng.bit_generator.state = state
        self._preference_cache = None

    def __repr__(self) -> str:
        return (
            f"Evolution(generation={self._current}, history={len(self._history)}, "
            f"population={self._history[self._current].genomes.shape[0]}, "
            f"path={self.path!r})"
        )
