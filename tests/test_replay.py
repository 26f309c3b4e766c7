"""Episodic replay: stored bytes, whole-episode and window sampling, FIFO eviction."""

import numpy as np
import pytest

from memrl_core.replay import EpisodicReplay


def make_episode(rng, n, ep_id):
    """An episode whose every entry encodes (episode id, step) so samples can be traced."""
    obs = np.stack([np.full(n + 1, ep_id), np.arange(n + 1)], 1).astype(np.float32)
    actions = (np.arange(n) + 10 * ep_id) % 4
    rewards = (ep_id + np.arange(n) / 100).astype(np.float32)
    terminated = np.zeros(n, bool)
    terminated[-1] = True
    return obs, actions.astype(np.int64), rewards, terminated


def test_bytes_per_step_tmaze():
    rb = EpisodicReplay(1000, (2,))
    # obs 2 float32 (8) + action int64 (8) + reward float32 (4) + terminated bool (1)
    assert rb.bytes_per_step == 2 * 4 + 8 + 4 + 1 == 21


def test_whole_episodes_padded_with_masks():
    rng = np.random.default_rng(0)
    rb = EpisodicReplay(1000, (2,))
    lengths = [3, 7, 5]
    eps = [make_episode(rng, n, i) for i, n in enumerate(lengths)]
    for e in eps:
        rb.add_episode(*e)
    assert rb.steps_stored == sum(lengths) and len(rb) == 3
    b = rb.sample(64, np.random.default_rng(1))
    assert b.obs.shape == (64, 8, 2) and b.actions.shape == (64, 7) and b.mask.shape == (64, 7)
    for i in range(64):
        ep = int(b.obs[i, 0, 0])
        obs, actions, rewards, term = eps[ep]
        n = lengths[ep]
        assert b.mask[i].sum() == n and b.mask[i, :n].all()
        np.testing.assert_array_equal(b.obs[i, : n + 1].numpy(), obs)
        np.testing.assert_array_equal(b.actions[i, :n].numpy(), actions)
        np.testing.assert_array_equal(b.rewards[i, :n].numpy(), rewards)
        assert (b.rewards[i, n:] == 0).all() and (b.terminated[i, n:] == 0).all()
        assert b.terminated[i, n - 1] == 1 and not b.has_prev[i]


def test_uniform_over_episodes_not_steps():
    rng = np.random.default_rng(0)
    rb = EpisodicReplay(10_000, (2,))
    for i, n in enumerate([1, 10, 100, 1000]):
        rb.add_episode(*make_episode(rng, n, i))
    ids = np.concatenate([rb.sample(500, rng).obs[:, 0, 0].numpy() for _ in range(8)])
    freq = np.bincount(ids.astype(int), minlength=4) / len(ids)
    assert np.abs(freq - 0.25).max() < 0.03  # sd ~0.007 for 4000 draws


def test_windows_of_length_k():
    rng = np.random.default_rng(0)
    rb = EpisodicReplay(1000, (2,))
    eps = [make_episode(rng, n, i) for i, n in enumerate([12, 3])]
    for e in eps:
        rb.add_episode(*e)
    b = rb.sample(2000, np.random.default_rng(2), context=4)
    assert b.obs.shape == (2000, 5, 2) and b.actions.shape == (2000, 4)
    starts = []
    for i in range(2000):
        ep, start = int(b.obs[i, 0, 0]), int(b.obs[i, 0, 1])
        obs, actions, _, _ = eps[ep]
        n = min(4, len(actions) - start)
        assert b.mask[i].sum() == n
        np.testing.assert_array_equal(b.obs[i, : n + 1].numpy(), obs[start:start + n + 1])
        np.testing.assert_array_equal(b.actions[i, :n].numpy(), actions[start:start + n])
        assert bool(b.has_prev[i]) == (start > 0)
        if start > 0:
            assert b.prev_action[i] == actions[start - 1]
        if ep == 0:
            starts.append(start)
        else:
            assert start == 0 and n == 3  # shorter than k: the whole episode
    # starts of the 12-step episode are uniform over 0 .. 12 - 4
    freq = np.bincount(starts, minlength=9) / len(starts)
    assert len(freq) == 9 and np.abs(freq - 1 / 9).max() < 0.04


def test_fifo_eviction_and_capacity():
    rng = np.random.default_rng(0)
    rb = EpisodicReplay(50, (2,))
    for i in range(30):  # episodes of 5 steps use 6 slots each: at most 8 fit in 50
        rb.add_episode(*make_episode(rng, 5, i))
        assert rb.steps_stored <= 50 and len(rb) <= 8
    ids = set(rb.sample(500, rng).obs[:, 0, 0].int().tolist())
    assert ids <= set(range(22, 30)) and 29 in ids  # only the newest survive
    b = rb.sample(100, rng)
    for i in range(100):
        ep = int(b.obs[i, 0, 0])
        np.testing.assert_array_equal(b.obs[i].numpy(), make_episode(rng, 5, ep)[0])


def test_state_dict_round_trip():
    rng = np.random.default_rng(0)
    rb = EpisodicReplay(100, (2,))
    for i in range(40):
        rb.add_episode(*make_episode(rng, 1 + i % 6, i))
    rb2 = EpisodicReplay(100, (2,))
    rb2.load_state_dict(rb.state_dict())
    b1, b2 = rb.sample(32, np.random.default_rng(5)), rb2.sample(32, np.random.default_rng(5))
    for f in b1.__dataclass_fields__:
        assert (getattr(b1, f) == getattr(b2, f)).all()
    for i in range(40, 50):  # both go on identically
        rb.add_episode(*make_episode(rng, 4, i))
        rb2.add_episode(*make_episode(rng, 4, i))
    assert rb._starts == rb2._starts and rb.steps_stored == rb2.steps_stored


def test_bad_input():
    rb = EpisodicReplay(10, (2,))
    with pytest.raises(ValueError, match="empty"):
        rb.sample(4, np.random.default_rng(0))
    obs, actions, rewards, term = make_episode(None, 3, 0)
    with pytest.raises(ValueError, match="n \\+ 1 observations"):
        rb.add_episode(obs[:3], actions, rewards, term)
    with pytest.raises(ValueError, match="exceeds the replay capacity"):
        rb.add_episode(*make_episode(None, 10, 0))
