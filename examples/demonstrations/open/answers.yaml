# The carton itself must be open.
concept.M: this
