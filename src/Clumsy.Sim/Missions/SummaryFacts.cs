namespace Clumsy.Sim.Missions;

/// <summary>What the summary reports beyond <see cref="MissionResult"/>.</summary>
/// <param name="Wall">Wall-clock time of the run.</param>
/// <param name="TickSamples">Ticks recorded (in memory: the pictures' and the summary's).</param>
/// <param name="Odometer">Distance driven, mm.</param>
/// <param name="Collided">Whether the vehicle touched an obstacle.</param>
/// <param name="MinClearance">Least clearance to an obstacle, mm (infinity if none).</param>
/// <param name="StopReason">Why the queue was stopped, or null.</param>
/// <param name="Problems">Output files that could not be written.</param>
internal sealed record SummaryFacts(TimeSpan Wall, int TickSamples, double Odometer, bool Collided, double MinClearance, string? StopReason, IReadOnlyList<string> Problems)
{
    /// <summary>The largest distance of the true pose from the planned path over the run, mm.</summary>
    public double MaxCrossTrack { get; init; }

    /// <summary>The tick where it was largest, or null without ticks.</summary>
    public TickSample? MaxCrossTrackAt { get; init; }

    /// <summary>Tick records streamed to run.jsonl.</summary>
    public long TicksWritten { get; init; }

    /// <summary>Records run.jsonl had to drop because its writer fell behind.</summary>
    public long Dropped { get; init; }

    /// <summary>The signal that interrupted the run (<c>SIGINT</c>, <c>SIGTERM</c>), or null.</summary>
    public string? Signal { get; init; }

    /// <summary>The vehicle's state once it was stopped, before the files were written.</summary>
    public SimulatedVehicleState Final { get; init; }
}
