"""Every layout of the fixed-weight product computes ``x W^T + b``, at any row count."""

import pytest
import torch

from cospeech.execution.product import KINDS, FixedProduct, intel_cpu, linear_run, onednn_available


@pytest.mark.parametrize("bias", [True, False], ids=["bias", "no-bias"])
@pytest.mark.parametrize("rows", [1, 5])
@pytest.mark.parametrize("built_for", [1, 5])
@pytest.mark.parametrize("kind", KINDS)
def test_every_layout_equals_linear(kind, built_for, rows, bias):
    if kind == "onednn" and not onednn_available():
        pytest.skip("oneDNN does not run here")
    torch.manual_seed(0)
    weight, x = torch.randn(12, 7), torch.randn(rows, 7)
    b = torch.randn(12) if bias else None
    product = FixedProduct.of(weight, b, built_for, kind)
    torch.testing.assert_close(product(x), torch.nn.functional.linear(x, weight, b))
    assert product.kind == kind and product.out_features == 12


def test_the_pick_and_its_errors():
    weight = torch.randn(4, 3)
    one_row = "transposed" if intel_cpu() or not onednn_available() else "onednn"
    assert FixedProduct.of(weight, None, 1).kind == one_row
    several = FixedProduct.of(weight, None, 8).kind
    assert several == ("onednn" if onednn_available() else "left")
    assert FixedProduct.of(weight.double(), None, 8).kind == "left"  # oneDNN: fp32 and bf16
    with pytest.raises(ValueError, match="kind must be one of"):
        FixedProduct.of(weight, None, 8, "sparse")


@pytest.mark.parametrize("kind", ["transposed", "left"])
def test_no_autograd_through_the_stored_weight(kind):
    weight = torch.randn(4, 3, requires_grad=True)
    product = FixedProduct.of(weight, None, 2, kind)
    assert not product.weight.requires_grad
    x = torch.randn(2, 3, requires_grad=True)
    product(x).sum().backward()  # the graph reaches x only
    assert x.grad is not None and weight.grad is None


def test_linear_run_writes_into_the_buffer_and_calls_other_layers_as_they_are():
    torch.manual_seed(0)
    layer, x = torch.nn.Linear(7, 12), torch.randn(3, 7)
    out = torch.full((5, 12), float("nan"))
    run = linear_run(layer, 3)
    assert isinstance(run, FixedProduct) and run.kind == "transposed"  # small: at any row count
    with torch.no_grad():
        assert run(x, out[1:4]).data_ptr() == out[1].data_ptr()
        torch.testing.assert_close(out[1:4], layer(x))
    assert out[0].isnan().all() and out[4].isnan().all()  # nothing written around it

    class Doubled(torch.nn.Linear):
        def forward(self, x):
            return 2 * super().forward(x)

    doubled = Doubled(7, 12)
    assert not isinstance(linear_run(doubled, 3), FixedProduct)
    with torch.no_grad():
        torch.testing.assert_close(linear_run(doubled, 3)(x, out[:3]), doubled(x))


@pytest.mark.parametrize("dtype", [torch.float32, torch.bfloat16])
def test_the_pick_runs_in_every_dtype(dtype):
    # oneDNN's bfloat16 kernels need AVX-512 where its fp32 ones do not: the pick must not
    # choose a layout that cannot run in the weight's dtype.
    torch.manual_seed(0)
    weight, x = torch.randn(12, 7, dtype=dtype), torch.randn(8, 7, dtype=dtype)
    product = FixedProduct.of(weight, None, 8)
    assert product.kind == ("onednn" if onednn_available(dtype) else "left")
    torch.testing.assert_close(product(x), x @ weight.t())
    if not onednn_available(dtype):
        with pytest.raises(ValueError, match="does not run in"):
            FixedProduct.of(weight, None, 8, "onednn")


@pytest.mark.parametrize(
    ("text", "intel"),
    [
        ("processor\t: 0\nvendor_id\t: GenuineIntel\n", True),
        ("processor\t: 0\nvendor_id\t: AuthenticAMD\n", False),
        ("processor\t: 0\n", True),  # no vendor: MKL's layout, as before
    ],
)
def test_the_cpu_vendor(tmp_path, text, intel):
    cpuinfo = tmp_path / "cpuinfo"
    cpuinfo.write_text(text)
    assert intel_cpu(cpuinfo) is intel
    assert intel_cpu(tmp_path / "missing") is True


def test_one_row_takes_onednn_off_intel(monkeypatch):
    # MKL's one-row kernels are its best on Intel CPUs only (an AVX2 AMD EPYC: oneDNN's packed
    # weight made a 30-s clip at batch one 1.14x faster).
    import cospeech.execution.product as product

    weight = torch.randn(12, 7)
    monkeypatch.setattr(product, "intel_cpu", lambda: True)
    assert FixedProduct.fastest(weight, 1) == "transposed"
    monkeypatch.setattr(product, "intel_cpu", lambda: False)
    assert FixedProduct.fastest(weight, 1) == ("onednn" if onednn_available() else "transposed")
    assert FixedProduct.fastest(weight.bfloat16(), 1) == "transposed"
