# expect: not valid YAML | line 4
name: broken
d0: [0.01
t_end: 1.0
