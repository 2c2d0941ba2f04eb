"""Demonstrations: teleoperation devices, a synthetic operator, robomimic-layout HDF5 recording,
rule-based segmentation, MimicGen-style augmentation, and the functions behind ``prism demos ...``.

Public API::

    collect(operator, task, n, out, seed, skill, num_envs)      record demos (prism.demos.collect)
    info(path) -> dict, format_info(dict) -> str                summary of a demo file
    replay(path, demo=None, video=None) -> dict                 re-execute stored actions, compare states
    augment(source_path, n, out_path, seed, ...) -> dict        MimicGen-style generation
    filter_dataset(path, out, successful_only=True, max_demos=None)
    merge_datasets(paths, out)
    recover(partial, out=None)                                  salvage demos from a crashed recording
    validate(path, ...)                                         raise DatasetError on any problem
    bench_demos() -> dict                                       collection time / augmentation rate

``collect`` and ``augment`` are both submodules and functions; they are imported eagerly here so that
the attributes ``prism.demos.collect`` / ``prism.demos.augment`` are always the functions. To reach the
modules use ``from prism.demos.collect import record_synthetic`` or ``sys.modules["prism.demos.collect"]``
(note ``import prism.demos.collect as m`` binds the function).
"""
from __future__ import annotations

from prism.demos.dataset_io import (DatasetError, filter_dataset, format_info, info, load_demo, merge_datasets,
                                    recover, scene_sha256, validate)
from prism.demos.devices import (Command, Device, DeviceError, KEYMAP_HELP, KeyboardDevice, ScriptDevice,
                                 SpaceMouseDevice, make_device)
from prism.demos.operator import DEFAULT_SKILL, SyntheticOperator
from prism.demos.recorder import DemoWriter, EpisodeBuffer, label_success, replay
from prism.demos.segment import SEGMENT_NAMES, segment_demo
from prism.demos.collect import bench_demos, record_synthetic, record_teleop  # noqa: E402
from prism.demos.collect import collect  # noqa: E402  (rebinds the name from the submodule to the function)
from prism.demos.augment import augment  # noqa: E402

__all__ = ["collect", "record_synthetic", "record_teleop", "bench_demos", "info", "format_info", "validate",
           "load_demo", "filter_dataset", "merge_datasets", "recover", "DatasetError", "scene_sha256", "replay",
           "DemoWriter", "EpisodeBuffer", "label_success", "augment", "SyntheticOperator", "DEFAULT_SKILL",
           "Command", "Device", "DeviceError", "KeyboardDevice", "SpaceMouseDevice", "ScriptDevice",
           "make_device", "KEYMAP_HELP", "segment_demo", "SEGMENT_NAMES"]
