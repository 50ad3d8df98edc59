"""The world batch and its owned parts: episodes, driver views, scenario checks, layouts,
obstacle slots."""
