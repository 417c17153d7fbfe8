# The paper's answers: keep B's content level, a closed interval [0.28, 0.32] around the final
# 0.30 L, no second range, and generalise the bowl to any liquid container.
kind.B.contentLevel: closed
lower.B.contentLevel: 0.28
upper.B.contentLevel: 0.32
another.B.contentLevel: no
concept.B: LiquidContainer
