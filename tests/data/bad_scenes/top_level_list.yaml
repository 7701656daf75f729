# expect: top level must be a mapping
- name: dam_break
- d0: 0.004
