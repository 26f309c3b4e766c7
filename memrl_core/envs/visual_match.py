"""Passive Visual Match (Ni et al. 2023, Sec. 5.1 and Appendix B; Hung et al. 2019).

The pixel-based counterpart of the Passive T-Maze: a colour shown at the start must be recalled
``phase2_len`` steps later, while apples pay immediate rewards in between. Table 1 of the paper
lists it with policy and reward memory length ``T`` and credit-assignment length ``<= 18``
(the longest shortest path in the ``7 x 11`` grid, ``7 + 11``): the final reward follows the
choice of square within a few steps, but the right choice needs the colour of phase 1.

The three phases and their rooms (``#`` wall, ``.`` floor, ``@`` agent start):

phase 1, the cue (the agent is shut in; one of the eight cells ``c`` around it, drawn at
random, shows the target colour, the other seven are walls)::

    ...........
    ....ccc....
    ....c@c....
    ....ccc....
    ...........
    ...........
    ...........

phase 2, the apple room: ``num_apples`` of the 22 cells ``a`` hold an apple
(see :data:`~memrl_core.envs.three_phase.APPLE_ROOM_ART`);

phase 3, the choice: three squares ``x`` show the three colours in a random order::

    ###########
    #.x..x..x.#
    #.........#
    #.........#
    ####...####
    ...#.@.#...
    ...#####...
"""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np

from memrl_core.envs.three_phase import (
    COLOURS,
    FLOOR,
    WALL,
    ThreePhaseGridEnv,
    parse_room,
    shortest_paths,
)

CUE_ROOM_ART = (
    "...........",
    "....ccc....",
    "....c@c....",
    "....ccc....",
    "...........",
    "...........",
    "...........",
)
CHOICE_ROOM_ART = (
    "###########",
    "#.x..x..x.#",
    "#.........#",
    "#.........#",
    "####...####",
    "...#.@.#...",
    "...#####...",
)
_CUE_ROOM, _CUE_MARKS = parse_room(CUE_ROOM_ART)
CUE_CELLS = _CUE_MARKS["c"]  # the 8 cells around the agent; one shows the colour
_CUE_ROOM[tuple(np.array(CUE_CELLS).T)] = WALL
CUE_START = _CUE_MARKS["@"][0]
CHOICE_ROOM, _CHOICE_MARKS = parse_room(CHOICE_ROOM_ART)
SQUARE_CELLS = _CHOICE_MARKS["x"]  # left, middle, right
CHOICE_START = _CHOICE_MARKS["@"][0]
# Phase 3 lasts at least the longest shortest walk from the start to a square (7: 4 up and 3
# sideways), so that every square is reached in time: the oracle then succeeds in every episode.
MIN_PHASE3_LEN = int(
    shortest_paths(CHOICE_ROOM != WALL, CHOICE_START)[0][tuple(np.array(SQUARE_CELLS).T)].max()
)


class PassiveVisualMatch(ThreePhaseGridEnv):
    """Passive Visual Match: memory length ``T``, credit-assignment length at most 18.

    Description
        A ``7 x 11`` grid world in three phases of fixed lengths (``T = phase1_len +
        phase2_len + phase3_len``). Phase 1: the agent stands shut in a cell and passively sees
        the target colour (red, blue or yellow, uniform) beside it. Phase 2: the apple room,
        ``num_apples`` apples at random cells; an eaten apple comes back ``respawn_time`` steps
        later. Phase 3: three squares show the three colours in a uniformly random order; the
        first square the agent steps on is its choice, and all three then disappear. The
        optimal policy eats apples in phase 2 and walks to the square of the target colour.
        ``phase2_len`` is the memory knob of the paper's Fig. 3 (60 to 1000 there).

    Actions
        ``Discrete(4)``: 0 = L (left), 1 = R (right), 2 = U (up), 3 = D (down), as in the
        T-Mazes. Walls (and, in phase 1, the colour cell) leave the agent in place. No no-op:
        bumping into a wall is one.

    Observation
        ``Box(0, 255, (5, 5, 3), uint8)``: the ``5 x 5`` cells centred on the agent as an RGB
        image, one pixel per cell (small enough for the paper's CNN, kernel 2, stride 1).
        Colours are :data:`~memrl_core.envs.three_phase.PALETTE`: floor grey, wall black, agent
        beige (always the centre pixel), apple green, the three colours red, blue, yellow;
        cells outside the map look like floor. The full map is ``render()``
        (``render_mode="rgb_array"``) or ``render_map(scale)``; the agent's view, enlarged, is
        ``render_view(scale)``.

    Rewards
        Phase 1: 0. Phase 2: ``apple_reward`` (1.0) per apple eaten. Phase 3: ``final_reward``
        (5.0) when the chosen square has the target colour, else 0; this is the success signal.
        Success rates: optimal 1, best Markovian 1/3 (without the phase-1 colour every square
        is equally likely to be the target). Returns: apples eaten + 5 for the optimal policy,
        apples eaten + 5/3 in expectation for the best Markovian one.

    Termination
        ``terminated = True`` after exactly ``T`` actions; never truncated. ``info`` holds
        ``t, phase, row, col, apples_eaten``, the hidden ``target`` (colour index 0, 1, 2) and
        ``chosen`` (colour index of the chosen square, -1 before the choice), and ``success``
        at the end.

    Registered ids
        ``memrl/PassiveVisualMatch-v0`` (kwargs ``phase2_len`` >= 1, default 60;
        ``phase1_len`` >= 1, default 15; ``phase3_len`` >= 7, default 15; ``num_apples`` in
        [1, 22], default 10; ``apple_reward`` 1.0, ``final_reward`` 5.0, ``respawn_time`` 20;
        ``render_mode`` ``"rgb_array"``). With the defaults ``T = 90``; the paper's longest
        run, ``phase2_len = 1000``, has ``T = 1030`` as in its Table 1.
    """

    name: ClassVar[str] = "PassiveVisualMatch"
    min_lengths: ClassVar[tuple[int, int, int]] = (1, 1, MIN_PHASE3_LEN)
    default_lengths: ClassVar[tuple[int, int, int]] = (15, 60, 15)

    def _draw_rooms(self) -> None:
        rng = self.np_random
        self.target = int(rng.integers(3))
        self.square_colours = tuple(int(k) for k in rng.permutation(3))  # left to right
        self.cue_cell = CUE_CELLS[int(rng.integers(len(CUE_CELLS)))]
        self.chosen = -1
        self._room1, self._start1 = _CUE_ROOM.copy(), CUE_START
        self._room1[self.cue_cell] = COLOURS[self.target]
        self._room3, self._start3 = CHOICE_ROOM.copy(), CHOICE_START
        for cell, k in zip(SQUARE_CELLS, self.square_colours, strict=True):
            self._room3[cell] = COLOURS[k]

    def _blocked_codes(self) -> tuple[int, ...]:
        return (WALL, *COLOURS) if self.phase == 1 else (WALL,)

    def _enter(self, row: int, col: int) -> float:
        code = int(self.board[row, col])
        if self.phase != 3 or code not in COLOURS:
            return 0.0
        self.chosen = COLOURS.index(code)
        for cell in SQUARE_CELLS:
            self.board[cell] = FLOOR
        return self.final_reward if self.chosen == self.target else 0.0

    def _task_info(self) -> dict[str, Any]:
        return {"target": self.target, "chosen": self.chosen}

    def _success(self) -> bool:
        return self.chosen == self.target
