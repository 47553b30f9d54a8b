"""Names every part of the report shares: the proposed controller, the seed's baseline in each simulation, and
the label of the NN-NFTSMC runs with the rigid-body gain set."""

from __future__ import annotations


#: The seed's baseline in each simulation.
PAPER_BASELINE = {1: "gftsmc", 2: "sosmc", 3: "sosmc"}

#: The proposed controller.
PROPOSED = "nn-nftsmc"

#: Label of the NN-NFTSMC runs with the gain set tuned for the rigid-body plant.
RIGID_LABEL = "(rigid-body gains)"
