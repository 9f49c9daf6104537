"""Regression pin of :meth:`Config.digest` (issue #21): every policy file stores its config's
digest, so a refactoring of :mod:`uavtrack.config` must not change it for any config.

The values below were computed from the code before the config module was split into a package
(commit 362e9ee); they are correct by construction only in that sense. The roll-response CSV
path of the J3Cub presets is resolved to an absolute path when they load, so their digest
depends on where the package lives: it is pinned with that path made relative to the package.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import pytest

import uavtrack
from uavtrack.config import PRESETS, Config, load_preset

PACKAGE = Path(uavtrack.__file__).parent

PRESET_DIGESTS = {
    "paper-game": "1eeb80b89a2f44b4e4804ead6e14fb474ab2c731291884d0a43b286ca0441e21",
    "paper-stochastic": "51b04c8e25bcea35222d24cdab77731f4a59b0f9a0dcaa8ced11b5c916a6fb8c",
    "quick-game": "d7b2d92437a40419201261b94fa7cd84f52a6ff1b8acd38c1893d9d71a402e3e",
    "quick-stochastic": "e034d9050ba82be8ebf3b25eb3a5128c04c8003c057f2a4af4fe81fd0960300b",
    # The road presets' targets were refitted on SUMO drives with issue 24 (computed then); the
    # presets before that are the *-generator ones, equal to them but for name and description.
    "road-stochastic": "b19ea41478bf50c83459ab9296878ba78142fe30af2a3d6f6a5ade4a07d72cb1",
    "quick-road": "0ba788111e0aff3ec2d32b90bcad8c5ac0eabc5cd5140825e098f34929e736d6",
    "road-generator": "bc57eedc1d61837cf5db717896028b4bf165083d98d6726ca580e2dfabfea1b1",
    "quick-road-generator": "767ffecb176b062a4a70688037071af44050b5b66dea9f9a2170659722cc4d81",
    "j3cub-stochastic": "24410213f058a733c59d9f9fa355fc8f94a7bdeaeed07c03545c5b339f2f58b3",
    "j3cub-paper": "317157aa3bc6476d10850f4a930c59e75bd45d2a4ffa51de7ed2bfec4c2a8c09",
    # Added with issue 23 (computed when they were added):
    "wing-stochastic": "d61dbc2a7a5c5f5ab59c4dd353ee2a382cbe39950f9859334b9fd03d9839c9fd",
    "wing-road": "3edbb9f3eae0c450ceb5fb4424594b1d4a59da6c33f9a46877e9eac16f08092b",  # issue 24
    "wing-road-generator": "9c4e4b1af5a16d8f9685a692613bdbf921c4cfa99a7fb3e7f0a0dcaa9cc79f5e",
    # Added with issue 26:
    "paper-multilinear": "4ef83803a37819ae505fa22a2bd061b24689ff901c45e7abcb3ee03dd2d1db98",
    "paper-fast": "012db1de1d264fba2a7be1f5b68b2769cbce841aab6f627308c3607f3ac69768",
    # Added with issue 27 (computed when it was added):
    "quick-wind": "d890477c1e9e4cb2d1dae5ca5c6c099007682edadbda24529ce9aa9082e7b157",
    "paper-wind": "0c766659375c2717635f5a7c8b28a0c8c5eccdc457b1b19f782fe1c4111eccb1",
    # Added with issue 27's JSBSim and road rows (the digests of the libraries flown there):
    "wing-wind": "26d2cf681a7ff854a3d727b3ee4f432ee01ffc20ca2c724e0ec97474271da777",
    "road-wind": "2a1c1c0844d9cea42360baf4f34836290073f684e10e472006f77a62ccd06a4a",
    "j3cub-wind": "d07bd45bd80bb26ea8f0880b5f49cc48ff2e0d4de576cb69f9a6198a34eb924a",
    "wing-road-wind": "b214c79f39f984dd1cd077ff16094c684b34903ecb49b5ef197e8e5676f72d47",
    # Added with issue 24 (the digest of the policy the SUMO study solved and flew):
    "sumo-road": "52a9de40f379359f55c655fbefb883198dad6feff44dd7f085208887310b38c4",
}

OVERRIDE_DIGESTS = [  # quick-stochastic with these overrides
    (
        {"solver": {"sampling": "lhs"}},
        "6515222642630b2db7a7413a8a97955e3c18dc7b0c900918440b9cbf7d1cee0d",
    ),
    (
        {"solver": {"sampling": "sobol", "samples": 64}},
        "dfa0701cc2e73df40fc7c85527a583ef5a76a848ba54f488ea8846c2ca2c0a2c",
    ),
    (
        {"seed": 7, "target": {"accel_std": 0.25}},
        "d5220e27237a7ceddabb032a9fbdc1e418b2bc0a4c3d1462120fc815417b20eb",
    ),
]


def _portable(cfg: Config) -> Config:
    """``cfg`` with a roll-response CSV inside the package named relative to the package."""
    rr = cfg.roll_response
    if rr.source != "csv":
        return cfg
    rel = Path(rr.csv_path).relative_to(PACKAGE).as_posix()
    return dataclasses.replace(cfg, roll_response=dataclasses.replace(rr, csv_path=rel))


def test_every_shipped_preset_is_pinned() -> None:
    shipped = {p.stem for p in (PACKAGE / "presets").glob("*.toml")}
    assert shipped == set(PRESETS) == set(PRESET_DIGESTS)


@pytest.mark.parametrize("preset", sorted(PRESET_DIGESTS))
def test_preset_digest_is_unchanged(preset: str) -> None:
    assert _portable(load_preset(preset)).digest() == PRESET_DIGESTS[preset]


@pytest.mark.parametrize(("overrides", "digest"), OVERRIDE_DIGESTS)
def test_overridden_digest_is_unchanged(overrides: dict, digest: str) -> None:
    assert load_preset("quick-stochastic").with_overrides(overrides).digest() == digest
