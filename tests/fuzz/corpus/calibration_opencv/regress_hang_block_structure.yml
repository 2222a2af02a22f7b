%YAML:1.
   d: d
 -0 --
K1