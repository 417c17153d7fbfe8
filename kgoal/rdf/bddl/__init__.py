"""BEHAVIOR-1K's BDDL activities as kgoal files: the synset hierarchy as an ontology module, the
`:init` as an environment state and the `:goal` as a SHACL goal, refusing what kgoal cannot say
exactly (`kgoal import bddl`)."""
