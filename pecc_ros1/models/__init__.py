"""Power, reaction-distance and average-speed models over (f, s_max): plugin interface (base), the default
numpy MLP (mlp; its torch fitting in mlp_torch), training with reports and plots (training), the lookup
table from saved models (table), and the train_models and models_table commands (cli, table_cli)."""
