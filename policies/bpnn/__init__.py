"""The paper's network: the BPNN, its training rule and checkpoints (:mod:`.network`), and
its policy on the table with the wrist head (:mod:`.table`)."""
