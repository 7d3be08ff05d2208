"""Studies: fine-tuning experiments over arms and seeds (render the data once, train, evaluate, report)."""
