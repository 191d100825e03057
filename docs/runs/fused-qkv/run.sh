#!/bin/bash
# Separate against fused Q/K/V projections, interleaved, alone on the host.
# separate: the tree as it is; fused: the same tree with fused-qkv.diff applied
# (self-attention's three projections as one product), both release builds.
# ./separate and ./fused are the two binaries.
for r in 1 2 3 4 5; do
  for v in separate fused; do
    ./$v bench train --workers 2 --activation relu --steps 20 --json \
      --only generator-factored,generator-plain,classifier-plain,classifier-factored >> $v-w2.jsonl
  done
done
for r in 1 2 3 4; do
  for v in separate fused; do
    ./$v bench train --workers 1 --activation relu --steps 20 --json \
      --only generator-factored,generator-plain,classifier-plain >> $v-w1.jsonl
  done
done
