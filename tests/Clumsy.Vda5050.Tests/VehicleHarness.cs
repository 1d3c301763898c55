using Clumsy.Sim;
using ClumsyCore;

namespace Clumsy.Vda5050.Tests;

/// <summary>A Vda5050Vehicle on a SimulatedVehicle in virtual time; every state it raises is kept and checked against the schema.</summary>
internal sealed class VehicleHarness : IDisposable
{
    private readonly IDisposable _participation;
    private readonly List<State> _states = [];
    private readonly HeaderStamper _stamper;

    public VehicleHarness(SimulatedVehicleOptions? sim = null, Vda5050VehicleOptions? options = null, PilotBase? pilot = null)
    {
        Clock = DriveClock.CreateVirtual();
        _participation = Clock.Participate("test");
        Pilot = pilot ?? new SimulatedVehicle("sim1", Clock, sim ?? new SimulatedVehicleOptions());
        Vehicle = new Vda5050Vehicle(Pilot, options ?? new Vda5050VehicleOptions { SerialNumber = "sim1", Capabilities = new VehicleCapabilities { MapId = Orders.Map } });
        _stamper = new HeaderStamper(Vehicle.Options.Manufacturer, Vehicle.Options.SerialNumber);
        Vehicle.StateChanged += (_, e) =>
        {
            lock (_states)
            {
                _states.Add(e.State);
            }
        };
    }

    public VirtualClock Clock { get; }

    public PilotBase Pilot { get; }

    public SimulatedVehicle Sim => (SimulatedVehicle)Pilot;

    public Vda5050Vehicle Vehicle { get; }

    public State Now => Vehicle.GetState();

    /// <summary>Every state <see cref="RunUntil"/> looked at (every 10 ms of vehicle time).</summary>
    public List<State> Polled { get; } = [];

    /// <summary>Every state raised so far.</summary>
    public IReadOnlyList<State> States
    {
        get
        {
            lock (_states)
            {
                return _states.ToList();
            }
        }
    }

    /// <summary>Lets virtual time run until the condition holds (checked every 10 ms); fails after <paramref name="seconds"/>.</summary>
    public TimeSpan RunUntil(Func<State, bool> condition, double seconds = 120)
    {
        long start = Clock.Timestamp;
        long end = start + DriveClock.ToNanoseconds(TimeSpan.FromSeconds(seconds));
        while (true)
        {
            State now = Vehicle.GetState();
            Polled.Add(now);
            if (condition(now))
            {
                break;
            }

            Assert.True(Clock.Timestamp < end, $"not reached within {seconds} s of vehicle time; state: {Vda5050Json.Serialize(Vehicle.GetState())}");
            Clock.Sleep(TimeSpan.FromMilliseconds(10));
        }

        return DriveClock.ToTimeSpan(Clock.Timestamp - start);
    }

    /// <summary>Lets virtual time run.</summary>
    public void Run(double seconds) => Clock.Sleep(TimeSpan.FromSeconds(seconds));

    public static InstantActions Instant(params (string Id, string Type)[] actions) => new()
    {
        HeaderId = 1,
        Actions = actions.Select(a => new VdaAction { ActionId = a.Id, ActionType = a.Type, BlockingType = BlockingType.Hard }).ToList(),
    };

    public static ActionStatus? Status(State s, string actionId) => s.ActionStates.FirstOrDefault(a => a.ActionId == actionId)?.ActionStatus;

    public static (double X, double Y) Position(State s) => (s.AgvPosition!.X, s.AgvPosition.Y);

    public void Dispose()
    {
        Vehicle.Dispose();
        Pilot.Dispose();
        _participation.Dispose();
        foreach (State s in States)
        {
            SchemaAssert.Valid("state", Vda5050Json.Serialize(_stamper.Stamp(s, "state")));
        }

        Assert.Equal(0, Vehicle.HandlerFailures);
    }
}
