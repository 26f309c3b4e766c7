"""The sequence encoders' contract (every registered encoder is a ``SeqEncoder``; incremental
form = full forward, causality, masks), PE, dropout, embedders."""

import copy
import math

import gymnasium as gym
import pytest
import torch

from memrl_core.agents.common import cpu_has_native_bf16
from memrl_core.models import (
    SEQ_ENCODERS,
    GPTEncoder,
    HistoryEncoder,
    LSTMEncoder,
    ModelConfig,
    PixelEmbedder,
    SeqEncoder,
    sinusoidal_positions,
)
from memrl_core.models.gpt import Dropout

torch.set_num_threads(1)

CONFIGS = {
    "lstm1": ModelConfig(encoder="lstm", layers=1),
    "lstm2": ModelConfig(encoder="lstm", layers=2),
    "gpt11": ModelConfig(encoder="gpt", layers=1, heads=1),
    "gpt22": ModelConfig(encoder="gpt", layers=2, heads=2),
    "gpt44": ModelConfig(encoder="gpt", layers=4, heads=4),
    "gpt22-capped": ModelConfig(encoder="gpt", layers=2, heads=2, attn_cap=2.0),
    "gpt22-qknorm": ModelConfig(encoder="gpt", layers=2, heads=2, qk_norm=2.0),
}
ENCODERS = [(name, lambda cfg=cfg: SEQ_ENCODERS[cfg.encoder](12, cfg, 40))
            for name, cfg in CONFIGS.items()]


def test_every_registered_encoder_is_tested():
    assert {cfg.encoder for cfg in CONFIGS.values()} == set(SEQ_ENCODERS)
    assert not isinstance(torch.nn.Linear(12, 128), SeqEncoder)  # no step, no initial_state


@pytest.mark.parametrize("make", [m for _, m in ENCODERS], ids=[n for n, _ in ENCODERS])
def test_step_equals_forward(make):
    """The ``SeqEncoder`` contract: forward ``[B, L, F] -> [B, L, out_dim]``, and ``step`` from
    ``initial_state`` gives forward's outputs one at a time."""
    torch.manual_seed(0)
    enc = make().eval()
    assert isinstance(enc, SeqEncoder) and enc.out_dim == 128
    x = torch.randn(3, 30, 12)
    with torch.no_grad():
        z = enc(x)
        state, ys = enc.initial_state(3), []
        for t in range(30):
            y, state = enc.step(x[:, t], state)
            assert y.shape == (3, 128)
            ys.append(y)
    assert z.shape == (3, 30, 128)
    assert torch.allclose(torch.stack(ys, 1), z, atol=1e-5, rtol=0)


@pytest.mark.parametrize("make", [m for _, m in ENCODERS], ids=[n for n, _ in ENCODERS])
def test_causal_and_right_padding(make):
    """z_t depends on x_1..x_t only, so right padding leaves the real steps unchanged and the
    mask zeroes the padded ones."""
    torch.manual_seed(1)
    enc = make().eval()
    x = torch.randn(2, 10, 12)
    x2 = x.clone()
    x2[:, 6:] = torch.randn(2, 4, 12)  # different "padding" after step 6
    mask = torch.zeros(2, 10, dtype=torch.bool)
    mask[:, :6] = True
    with torch.no_grad():
        z, z2 = enc(x, mask), enc(x2, mask)
        short = enc(x[:, :6])
    assert torch.allclose(z[:, :6], short, atol=1e-5)
    assert torch.allclose(z2[:, :6], short, atol=1e-5)
    assert (z[:, 6:] == 0).all()


def test_sinusoidal_positions_formula():
    d = 16
    pe = sinusoidal_positions(50, d)
    for t in (0, 1, 7, 49):
        for i in range(d // 2):
            angle = t / 10000 ** (2 * i / d)
            assert pe[t, 2 * i].item() == pytest.approx(math.sin(angle), abs=1e-5)
            assert pe[t, 2 * i + 1].item() == pytest.approx(math.cos(angle), abs=1e-5)


def test_dropout_rate_and_scale():
    torch.manual_seed(0)
    drop = Dropout(0.1).train()
    x = torch.ones(1_000_000)
    y = drop(x)
    dropped = (y == 0).float().mean().item()
    assert abs(dropped - 0.1) < 0.002  # binomial sd 3e-4
    assert torch.allclose(y[y != 0], torch.full_like(y[y != 0], 1 / 0.9))
    assert torch.equal(drop.eval()(x), x)


def test_attention_soft_cap_against_a_hand_computation():
    """One head, one block: the capped weights are ``softmax(c tanh(s / c))`` of the causal
    logits ``s = q.k / sqrt(d)``, computed here from the block's own q/k/v projections, and no
    weight of a row falls below ``e^{-2c}`` times the row's largest."""
    from memrl_core.models.gpt import CausalSelfAttention

    torch.manual_seed(3)
    d, n, cap = 8, 6, 1.5
    attn = CausalSelfAttention(d, heads=1, dropout=0.0, cap=cap).eval()
    with torch.no_grad():
        attn.qkv.weight.mul_(20.0)  # large logits, so the cap binds
        u = torch.randn(1, n, d)
        q, k, v = (u[0] @ w.T + b for w, b in zip(attn.qkv.weight.split(d),
                                                  attn.qkv.bias.split(d), strict=True))
        rows = []
        for i in range(n):
            s = torch.tensor([float(q[i] @ k[j]) / math.sqrt(d) for j in range(i + 1)])
            w = torch.softmax(cap * torch.tanh(s / cap), 0)
            assert w.min() >= math.exp(-2 * cap) * w.max() - 1e-7
            rows.append(w @ v[: i + 1])
        expected = torch.stack(rows) @ attn.proj.weight.T + attn.proj.bias
        assert torch.allclose(attn(u)[0], expected, atol=1e-4)
        plain = CausalSelfAttention(d, heads=1, dropout=0.0).eval()
        plain.load_state_dict(attn.state_dict())
        assert not torch.allclose(plain(u), attn(u), atol=1e-2)  # the cap changed something


def test_attention_qk_norm_against_a_hand_computation():
    """Two heads, one block: with ``qk_norm = b`` the weights of head ``h`` are the softmax of
    ``b cos(q_i, k_j)`` over the causal row, computed here from the block's own projections,
    so no weight falls below ``e^{-2b}`` times the row's largest, however large the logits
    would be without it."""
    from memrl_core.models.gpt import CausalSelfAttention

    torch.manual_seed(4)
    d, n, b, heads = 8, 6, 1.5, 2
    attn = CausalSelfAttention(d, heads=heads, dropout=0.0, qk_norm=b).eval()
    with torch.no_grad():
        attn.qkv.weight.mul_(20.0)  # logits of hundreds without the normalisation
        u = torch.randn(1, n, d)
        q, k, v = (u[0] @ w.T + c for w, c in zip(attn.qkv.weight.split(d),
                                                  attn.qkv.bias.split(d), strict=True))
        h = d // heads
        out = torch.zeros(n, d)
        for head in range(heads):
            cols = slice(head * h, (head + 1) * h)
            for i in range(n):
                s = torch.tensor([b * float(torch.cosine_similarity(q[i, cols], k[j, cols], 0))
                                  for j in range(i + 1)])
                w = torch.softmax(s, 0)
                assert w.min() >= math.exp(-2 * b) * w.max() - 1e-7
                out[i, cols] = w @ v[: i + 1, cols]
        expected = out @ attn.proj.weight.T + attn.proj.bias
        assert torch.allclose(attn(u)[0], expected, atol=1e-4)
    with pytest.raises(ValueError, match="one way"):
        CausalSelfAttention(d, heads=1, dropout=0.0, cap=1.0, qk_norm=1.0)
    with pytest.raises(ValueError, match="one way"):
        ModelConfig(encoder="gpt", attn_cap=3.0, qk_norm=3.0).validate()


def test_a_saturated_cap_passes_no_gradient_and_qk_norm_does():
    """The trap of the soft cap: when every logit of a row lies far below ``-c``, the row is
    uniform and ``d/ds [c tanh(s / c)] = 1 - tanh(s / c)^2`` is about ``e^{-2|s|/c}``, so the
    query gets no gradient towards any key. The same queries and keys under QK normalisation
    keep a gradient on the query thousands of times larger."""
    from memrl_core.models.gpt import CausalSelfAttention

    torch.manual_seed(5)
    d, n = 8, 5
    u = torch.randn(1, n, d)
    grads = {}
    for name, kwargs in (("cap", {"cap": 3.0}), ("qk_norm", {"qk_norm": 3.0})):
        attn = CausalSelfAttention(d, heads=1, dropout=0.0, **kwargs)
        with torch.no_grad():
            attn.qkv.weight.zero_()
            attn.qkv.bias.zero_()
            attn.qkv.bias[:d] = torch.linspace(1.0, 2.0, d)  # q: the same for every step
            attn.qkv.bias[d:2 * d] = -torch.linspace(1.0, 2.0, d)  # k: opposite to q
            attn.qkv.weight[d:2 * d] = 0.05 * torch.randn(d, d)  # keys differ a little
            attn.qkv.weight[2 * d:] = torch.eye(d)  # values: the input
            attn.qkv.weight[:d].mul_(0)
            if name == "cap":  # logits near -cos * |q||k| / sqrt(d): far below -3
                attn.qkv.bias[:2 * d].mul_(6.0)
        w = attn.weights(u)[0][0, 0, -1]
        assert w.max() - w.min() < (1e-3 if name == "cap" else 0.2)  # nearly uniform rows
        attn(u)[0, -1].sum().backward()
        grads[name] = attn.qkv.bias.grad[:d].norm().item()  # the query's gradient
    assert grads["cap"] < 1e-4 and grads["qk_norm"] > 1e3 * grads["cap"] + 1e-2


def test_gpt_too_long_and_bad_heads():
    with pytest.raises(ValueError, match="num_heads=3 must divide hidden_size=128"):
        GPTEncoder(4, 128, 1, 3)
    enc = GPTEncoder(4, 128, 1, 1, max_len=5)
    with pytest.raises(ValueError, match="max_len=5"):
        enc(torch.zeros(1, 6, 4))


def test_paper_embedding_sizes():
    obs = gym.spaces.Box(-1, 1, (2,))
    act = gym.spaces.Discrete(4)
    lstm = HistoryEncoder(obs, act, ModelConfig(encoder="lstm"))
    gpt = HistoryEncoder(obs, act, ModelConfig(encoder="gpt"))
    # Table 2: obs 32 + act 16 into an LSTM of 128; Table 3: 64 + 64 into GPT of width 128
    assert lstm.seq.lstm.input_size == 32 + 16 and lstm.seq.lstm.hidden_size == 128
    assert gpt.seq.inp.in_features == 64 + 64 and gpt.out_dim == 128
    z = gpt(torch.zeros(5, 7, 2), torch.zeros(5, 7, 4))
    assert z.shape == (5, 7, 128)


def test_pixel_embedder_on_random_images():
    """Tables 2-3: channels (8, 16), kernel 2, stride 1 -> each conv shrinks H, W by 1; then
    Linear to 100; no action embedding."""
    torch.manual_seed(0)
    emb = PixelEmbedder((3, 7, 5))
    assert emb.fc[0].in_features == 16 * (7 - 2) * (5 - 2)
    images = torch.rand(4, 6, 3, 7, 5)
    y = emb(images)
    assert y.shape == (4, 6, 100) and (y >= 0).all()
    history = HistoryEncoder(gym.spaces.Box(0, 1, (3, 7, 5)), gym.spaces.Discrete(3),
                             ModelConfig(encoder="gpt"))
    assert history.pixel and history.act_embedder is None
    assert history.seq.inp.in_features == 100
    z = history(images, torch.zeros(4, 6, 3))
    assert z.shape == (4, 6, 128)
    with pytest.raises(ValueError, match="too small"):
        PixelEmbedder((3, 2, 2))


@pytest.mark.parametrize("layers", [1, 2])
def test_lstm_under_bf16_autocast_matches_the_plain_lstm_in_bfloat16(layers):
    """Under bf16 autocast the encoder runs its own bfloat16 path (module docstring of
    :mod:`memrl_core.models.lstm`): the same outputs as ``nn.LSTM`` in bfloat16 (a bfloat16
    copy of the module fed bfloat16 inputs), and float32 gradients on the float32 weights
    that equal the bfloat16 copy's gradients cast up."""
    torch.manual_seed(0)
    enc = LSTMEncoder(12, 32, layers)
    ref = copy.deepcopy(enc.lstm).to(torch.bfloat16)
    x = torch.randn(5, 9, 12)
    with torch.autocast("cpu", dtype=torch.bfloat16):
        z = enc(x)
        # autocast's own LSTM path, oneDNN's bfloat16 LSTM: the same numbers, slower; a CPU
        # without native bfloat16 has no such primitive (autocast's path fails there)
        z_autocast = enc.lstm(x)[0] if cpu_has_native_bf16() else z
    z_ref, _ = ref(x.to(torch.bfloat16))
    assert z.dtype == torch.bfloat16
    torch.testing.assert_close(z, z_ref, rtol=0, atol=0)
    torch.testing.assert_close(z, z_autocast, rtol=0, atol=0)
    z.float().square().sum().backward()
    z_ref.float().square().sum().backward()
    for p, q in zip(enc.lstm.parameters(), ref.parameters(), strict=True):
        assert p.grad.dtype == torch.float32
        torch.testing.assert_close(p.grad, q.grad.float(), rtol=1e-2, atol=1e-2)
