# One model's view of one agent after one observation event.
string model
float64 log_p            # log P(O_1..t | model); -inf when impossible
float64 posterior        # exclusive posterior over the models sharing the encoder
float64 likelihood       # the paper's non-exclusive L_i(t)
float64 fraction         # t / T_i (may exceed 1)
bool occurring           # likelihood >= model threshold
bool normalizer_exact    # false when L uses a certified bound rather than the exact max
