# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""Every scene family keeps the family interface, with seeds it is never tuned on."""
import inspect

from mvbayes_ros.data import families
from mvbayes_ros.data.synthetic import SyntheticScene
import pytest


def test_registry_finds_the_studio_and_refuses_unknown_names():
    assert 'studio' in families.family_names()
    with pytest.raises(ValueError, match='unknown scene family'):
        families.load_family('no_such_family')


@pytest.mark.parametrize('name', families.family_names())
def test_family_interface(name):
    family = families.load_family(name)
    assert family.NAME == name and family.DESCRIPTION
    assert len(family.CHECK_SEEDS) >= 1 and len(family.TUNE_SEEDS) >= 1
    assert not set(family.TUNE_SEEDS) & set(family.CHECK_SEEDS)
    parameters = inspect.signature(family.make_scene).parameters
    assert parameters['detection_model'].default == 'shelf_measured'
    scene = family.make_scene(family.CHECK_SEEDS[0], num_frames=5)
    assert isinstance(scene, SyntheticScene) and len(scene) == 5
    assert scene.frame(4).fields     # renders
