"""Segmentation of an unlabelled demonstration into named actions.

- :mod:`~dominfer.ingest.segment.segmentation`: :func:`segment`, the entry;
- :mod:`~dominfer.ingest.segment.object_motion`: where hand-moved objects rest and when they are
  carried, from their own poses (demonstrations without a tracked gripper);
- :mod:`~dominfer.ingest.segment.action_effects`: the typical effects of the vocabulary's
  actions, and naming a change by them.
"""

from dominfer.ingest.segment.segmentation import SegmentationConfig, segment

__all__ = ["SegmentationConfig", "segment"]
