//! A small dense neural network: sigmoid hidden layers, linear input and
//! output, backpropagation with momentum and delta-bar-delta learning rates
//! (thesis §6.1). No robotics in it.
