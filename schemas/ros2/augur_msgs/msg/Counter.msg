# A named counter.
string name
uint64 value
