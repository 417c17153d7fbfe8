# The cup should end up within 5 cm of where it was put on the front table; any cup will do.
kind.C2.location: box
size.C2.location: 0.05
concept.C2: Cup
