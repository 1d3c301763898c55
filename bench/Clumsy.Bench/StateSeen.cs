namespace Clumsy.Bench;


/// <summary>A state the master received: when (Stopwatch and wall clock), the vehicle's header timestamp, and what it said (with the ids of its actionStates).</summary>
internal sealed record StateSeen(long At, DateTime ReceivedUtc, DateTime StampUtc, string? OrderId, bool Driving, bool Paused, string? LastNodeId, IReadOnlyList<string> ActionIds);
