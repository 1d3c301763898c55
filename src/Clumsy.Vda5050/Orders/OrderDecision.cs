namespace Clumsy.Vda5050;

/// <summary>The decision on a received order.</summary>
/// <param name="Outcome">What became of it.</param>
/// <param name="Errors">The errors to report when it was rejected; empty otherwise.</param>
/// <remarks><b>Threads.</b> Immutable; any thread.</remarks>
public sealed record OrderDecision(OrderOutcome Outcome, IReadOnlyList<Vda5050Error> Errors);
