%YAML:1.
 a:P
0 --
