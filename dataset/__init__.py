"""The dataset pipeline, above the renderer (`render`) and the ground truth (`groundtruth`): a dataset's config
(`config`), shards, the manifest, worker processes, the sample writer (`sample`: images, labels, metadata), the
user's own folders, and the subcommands that make and inspect datasets (`cli`: render, check, preview, stats)."""
