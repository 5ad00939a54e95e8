// qmpc: will this MPC still be right in float or fixed point, and what does each choice cost?

#include "app.hpp"

#include <iostream>

int main(int argc, char** argv) { return qmpc::cli::run_app(argc, argv, std::cout, std::cerr); }
