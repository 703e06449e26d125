emofap-asm 1
# truncated model (fuzz seed): the header, then the mean shape cut short
levels 3
half 6
mean
-64.438998408773614 -30.41605885
