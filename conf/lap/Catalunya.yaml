# @package _global_
defaults:
  - circuit

track:
  name: Catalunya
