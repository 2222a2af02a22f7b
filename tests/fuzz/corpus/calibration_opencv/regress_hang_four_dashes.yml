%YAML:1.0
----matrixYAML:1.0
----matrix
   rows: 3
   a:30540663372
   rows: 3
   a:3054066337268450, 0. ]
