"""Key-to-Door (Ni et al. 2023, Sec. 5.2 and Appendix B; Raposo et al. 2021, Hung et al. 2019).

The pixel-based counterpart of the Active T-Maze: picking up a key in phase 1 is what opens the
door, and earns the final reward, ``phase2_len`` steps later; apples in between pay immediate
rewards that have nothing to do with the key. Table 1 of the paper lists it with short policy
memory and reward memory and credit-assignment lengths ``T``: the action that earns the final
reward is taken in phase 1.

The three phases and their rooms (``#`` wall, ``.`` floor):

phase 1, the key: the key sits on one of the ten cells ``k`` and the agent starts on one of
the ten cells ``s``, both uniform::

    ..#######..
    ..#kkkkk#..
    ..#kkkkk#..
    ..##...##..
    ..#sssss#..
    ..#sssss#..
    ..#######..

phase 2, the apple room (see :data:`~memrl_core.envs.three_phase.APPLE_ROOM_ART`);

phase 3, the door ``D``, which only a key opens; the agent starts at ``@``::

    ....###....
    ...##D##...
    ...#...#...
    ...#.@.#...
    ...#...#...
    ...#####...
    ...........
"""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np

from memrl_core.envs.three_phase import (
    DOOR,
    FLOOR,
    KEY,
    WALL,
    ThreePhaseGridEnv,
    parse_room,
    shortest_paths,
)

KEY_ROOM_ART = (
    "..#######..",
    "..#kkkkk#..",
    "..#kkkkk#..",
    "..##...##..",
    "..#sssss#..",
    "..#sssss#..",
    "..#######..",
)
DOOR_ROOM_ART = (
    "....###....",
    "...##D##...",
    "...#...#...",
    "...#.@.#...",
    "...#...#...",
    "...#####...",
    "...........",
)
KEY_ROOM, _KEY_MARKS = parse_room(KEY_ROOM_ART)
KEY_CELLS, START_CELLS = _KEY_MARKS["k"], _KEY_MARKS["s"]
KEY_CELLS_ARRAY = tuple(np.array(KEY_CELLS).T)  # fancy index of the ten key cells
DOOR_ROOM, _DOOR_MARKS = parse_room(DOOR_ROOM_ART)
DOOR_CELL, DOOR_START = _DOOR_MARKS["D"][0], _DOOR_MARKS["@"][0]
DOOR_ROOM[DOOR_CELL] = DOOR
# Phase 1 must last as long as the longest shortest walk from a start cell to a key cell (8: a
# bottom corner to the opposite top corner, through the gap in the middle wall), so that the
# oracle fetches the key in every episode; phase 3 must let it walk the 2 steps to the door.
MIN_PHASE1_LEN = max(
    int(shortest_paths(KEY_ROOM != WALL, s)[0][KEY_CELLS_ARRAY].max()) for s in START_CELLS
)
MIN_PHASE3_LEN = int(shortest_paths(DOOR_ROOM != WALL, DOOR_START)[0][DOOR_CELL])


class KeyToDoor(ThreePhaseGridEnv):
    """Key-to-Door: short policy memory, credit-assignment length ``T``.

    Description
        A ``7 x 11`` grid world in three phases of fixed lengths (``T = phase1_len +
        phase2_len + phase3_len``). Phase 1: a room with a key (random cell) that the agent
        picks up by stepping on it; nothing pays for it. Phase 2: the apple room, as in
        :class:`~memrl_core.envs.visual_match.PassiveVisualMatch`. Phase 3: a small room with a
        door two steps above the start; with the key the agent can step into the door, which
        opens (the key is used up) and pays the final reward; without it the door is a wall.
        The optimal policy fetches the key, eats apples, and opens the door. ``phase2_len`` is
        the credit-assignment knob of the paper's Fig. 4 (60 to 500 there).

    Actions
        ``Discrete(4)``: 0 = L (left), 1 = R (right), 2 = U (up), 3 = D (down), as in the
        T-Mazes. Walls (and the door, without the key) leave the agent in place. No no-op.

    Observation
        ``Box(0, 255, (5, 5, 3), uint8)``: the ``5 x 5`` cells centred on the agent as an RGB
        image, one pixel per cell: floor grey, wall black, agent beige (the centre pixel),
        apple green, key brown, door cyan; outside the map looks like floor. Whether the agent
        holds the key is not shown. The full map is ``render()`` (``render_mode="rgb_array"``)
        or ``render_map(scale)``; the agent's view, enlarged, is ``render_view(scale)``.

    Rewards
        Phase 1: 0 (the key pays nothing). Phase 2: ``apple_reward`` (1.0) per apple eaten.
        Phase 3: ``final_reward`` (5.0) once, when the door opens; this is the success signal.
        The paper's reference without long-term credit assignment is the policy greedy for
        immediate reward: it has no reason to fetch the key, so its success rate is 0 and its
        return is the apples it eats; the optimal policy earns the same apples + 5.

    Termination
        ``terminated = True`` after exactly ``T`` actions; never truncated. ``info`` holds
        ``t, phase, row, col, apples_eaten``, the hidden ``has_key`` and ``door_open``, and
        ``success`` (the door was opened) at the end.

    Registered ids
        ``memrl/KeyToDoor-v0`` (kwargs ``phase2_len`` >= 1, default 60; ``phase1_len`` >= 8,
        default 15; ``phase3_len`` >= 2, default 15; ``num_apples`` in [1, 22], default 10;
        ``apple_reward`` 1.0, ``final_reward`` 5.0, ``respawn_time`` 20; ``render_mode``
        ``"rgb_array"``). With the defaults ``T = 90``; ``phase2_len = 500`` gives the paper's
        Table 1 horizon ``T = 530``.
    """

    name: ClassVar[str] = "KeyToDoor"
    min_lengths: ClassVar[tuple[int, int, int]] = (MIN_PHASE1_LEN, 1, MIN_PHASE3_LEN)
    default_lengths: ClassVar[tuple[int, int, int]] = (15, 60, 15)

    def _draw_rooms(self) -> None:
        rng = self.np_random
        self.key_cell = KEY_CELLS[int(rng.integers(len(KEY_CELLS)))]
        self.has_key, self.door_open = False, False
        self._start1 = START_CELLS[int(rng.integers(len(START_CELLS)))]
        self._room1 = KEY_ROOM.copy()
        self._room1[self.key_cell] = KEY
        self._room3, self._start3 = DOOR_ROOM, DOOR_START

    def _blocked_codes(self) -> tuple[int, ...]:
        return (WALL,) if self.has_key else (WALL, DOOR)

    def _enter(self, row: int, col: int) -> float:
        code = int(self.board[row, col])
        if code == KEY:
            self.has_key = True
            self.board[row, col] = FLOOR
        elif code == DOOR:  # only reachable with the key
            self.has_key, self.door_open = False, True
            self.board[row, col] = FLOOR
            return self.final_reward
        return 0.0

    def _task_info(self) -> dict[str, Any]:
        return {"has_key": self.has_key, "door_open": self.door_open}

    def _success(self) -> bool:
        return self.door_open
