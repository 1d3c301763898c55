namespace ClumsyCore;

/// <summary>A key of a JSON object that <see cref="StrictJson.CheckProperties"/> refuses: unknown, or given more than once.</summary>
/// <param name="Name">The key, as it is in the input.</param>
/// <param name="Unknown">Whether the key is not one of the known keys (then it is refused however often it appears).</param>
/// <param name="Count">How many times the key appears in the object.</param>
/// <param name="Suggestion">For an unknown key, the known key it is probably a misspelling of, or null.</param>
internal sealed record StrictJsonPropertyProblem(string Name, bool Unknown, int Count, string? Suggestion);
