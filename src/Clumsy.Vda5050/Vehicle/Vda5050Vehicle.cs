using System.Globalization;
using ClumsyCore;

namespace Clumsy.Vda5050;

/// <summary>
/// A VDA 5050 vehicle on top of a <see cref="PilotBase"/>: it takes orders and instant actions,
/// drives each released edge as a DriveTask with <see cref="SteeringLineFollowing"/> (or, along an edge's NURBS trajectory, <see cref="SteeringPathFollowing"/>) on the pilot,
/// and keeps the state a master control reads (§6.10). No MQTT here: a transport feeds
/// <see cref="ReceiveOrder(ReadOnlySpan{byte})"/> and <see cref="ReceiveInstantActions(ReadOnlySpan{byte})"/>
/// and publishes what <see cref="StateChanged"/> hands it.
/// </summary>
/// <remarks>
/// <para><b>Driving.</b> Each released edge from the last node reached to the next one becomes one
/// DriveTask on the pilot: the straight line between the two node positions (metres converted to
/// millimetres in <see cref="Units"/>), at <see cref="Vda5050VehicleOptions.Speed"/> or the edge's
/// <c>maxSpeed</c>, backwards for an edge driven with orientation π. When the movement has ended the
/// node counts as traversed if the pose is within its <c>allowedDeviationXY</c>/<c>Theta</c>
/// (§6.10.2): it leaves <c>nodeStates</c> with the edge before it, and becomes
/// <c>lastNodeId</c>/<c>lastNodeSequenceId</c>. The vehicle stops at the last released node (the
/// decision point) and waits there for an update; the horizon is reported with <c>released: false</c>.</para>
/// <para><b>Why not through <see cref="SimpleAgvInterface"/>.</b> The queue decides what runs when
/// a row is queued; an order decides it at each node: updates extend the base while an edge is
/// driven, a pause must resume the same edge, a cancel drops what is left without failing or
/// skipping rows, and <c>nodeStates</c> must change in the same step as the decision to drive on.
/// So the vehicle runs its own single worker thread and makes that decision under its own lock.
/// Nothing of the safety chain is lost: the watchdog, <c>DriveStop</c> and the zeroing belong to
/// the DriveTask and the pilot, which are used exactly as the queue uses them; and like the queue
/// after a safety stop, the vehicle halts on its own.</para>
/// <para><b>Protective field.</b> Each edge's DriveTask has a <see cref="ProtectiveFieldCheck"/>
/// (unless <see cref="Vda5050VehicleOptions.ProtectiveField"/> is off): an obstacle within the
/// stopping distance stops the vehicle (drives zeroed by the engine); the state reports
/// <c>safetyState.fieldViolation</c> and a <c>fieldViolation</c> WARNING while a
/// <see cref="WaitForClearance"/> DriveTask waits for a clear way, then the same edge is driven on.</para>
/// <para><b>Safety stops.</b> A DriveTask of an order ended by the watchdog, by
/// <see cref="PilotBase.DriveStop"/>, by a fault of the movement, or by any stop the vehicle did not
/// ask for, is reported as a FATAL <c>safetyStop</c> error, and so is an edge that ended outside its
/// end node's deviation (<c>nodeNotReached</c>). The vehicle then does not move on by itself: the
/// order is kept, and it drives again only after <see cref="ResetSafetyStop"/> (a person at the
/// vehicle).</para>
/// <para><b>Node and edge actions.</b> <c>wait</c>, <c>pick</c>, <c>drop</c>, simulated by time
/// (see <c>OrderActionRunner</c>), announced WAITING with the order or update that brings them
/// (horizon ones too; those of a horizon an update replaces are dropped). A node's actions are
/// triggered in order when it is traversed (the first node's on acceptance); an edge's when the
/// vehicle enters it, that is when it is about to drive it: released, not paused, and no SOFT or
/// HARD action of the node before it left (§6.10.2), and, when the edge has SOFT or HARD actions,
/// the vehicle come to rest (§6.12: "Vehicle must not drive" while they run). HARD runs alone
/// (§6.12); HARD and SOFT hold the vehicle where it stands, on the node or at the start of the
/// edge, until they end; NONE runs on while it drives. An edge action still running when the edge's end node is traversed is
/// FINISHED there (§6.10.2, §6.7: it is active only while the vehicle is on the edge). startPause
/// pauses the actions as well as the driving (§6.8.2: "All actions will be paused"): a running one is
/// PAUSED (§6.11) with its time standing still and none starts, until stopPause resumes them
/// ("All paused actions will be resumed") with the time they had left; cancelOrder FAILS every
/// action not yet ended (§6.6.3), paused ones too.</para>
/// <para><b>Instant actions.</b> <c>startPause</c> (RUNNING until the vehicle stands, then FINISHED
/// and <c>paused</c>), <c>stopPause</c> (the edge is driven on), <c>cancelOrder</c> (the vehicle stops
/// where it is; RUNNING until it stands, then FINISHED; without an order FAILED with a
/// <c>noOrderToCancel</c> warning, §6.6.3.2), <c>stateRequest</c>, <c>factsheetRequest</c> (through
/// <see cref="FactsheetRequested"/>). Others are FAILED with an
/// <c>instantActionError</c> warning.</para>
/// <para><b>Threads.</b> Every public member may be called from any thread. Messages are handled
/// on the caller's thread; the edges are driven by the vehicle's worker thread and the pose is
/// sampled by its monitor thread, both started on the pilot's clock (so they take part in a
/// <see cref="VirtualClock"/>). <see cref="StateChanged"/> is raised on whichever of these threads
/// made the change, one handler call at a time and in the order of the changes; a handler must be
/// short and must not wait on the clock. No lock of the vehicle is held while a DriveTask is
/// waited for.</para>
/// </remarks>
public sealed class Vda5050Vehicle : IDisposable
{
    private const int MaxWarnings = 32;

    private readonly Lock _lock = new();
    private readonly Lock _raiseLock = new();
    private readonly PilotBase _pilot;
    private readonly OrderBook _book;
    private readonly ClockSignal _wake;
    private readonly ClockSignal _stopMonitor;
    private readonly ClockSignal _workerExited;
    private readonly ClockSignal _monitorExited;
    private readonly List<ActionState> _actionStates = [];
    private readonly OrderActionRunner _actions;
    private readonly List<Vda5050Error> _warnings = [];
    private readonly List<Vda5050Error> _fatal = [];

    /// <summary>Instant actions that finish once the vehicle stands (startPause, cancelOrder). Under <see cref="_lock"/>.</summary>
    private readonly List<ActionState> _untilStandstill = [];

    private DriveTask? _task;
    private bool _stopRequestedByUs;
    private bool _clearing;
    private Vda5050Error? _fieldViolation;

    /// <summary>The state's <c>newBaseRequest</c>, as the monitor last found it. Under the lock.</summary>
    private bool _newBaseRequest;

    /// <summary>How far the vehicle has moved (by its odometry, else its pose) since the last node it traversed, mm. Under the lock.</summary>
    private double _distanceSinceLastNode;
    private bool _pauseRequested;
    private bool _paused;
    private bool _halted;
    private bool _moving;
    private bool _disposed;
    private long _generation;
    private Velocity _velocity = new() { Vx = 0, Vy = 0, Omega = 0 };
    private long _handlerFailures;
    private Exception? _lastHandlerFailure;

    /// <summary>Creates the vehicle and starts its worker and monitor threads on the pilot's clock.</summary>
    /// <param name="pilot">The vehicle it drives (simulated or real).</param>
    /// <param name="options">Its parameters.</param>
    /// <exception cref="ArgumentNullException">An argument is null.</exception>
    /// <exception cref="ArgumentException">An option is out of range.</exception>
    public Vda5050Vehicle(PilotBase pilot, Vda5050VehicleOptions options)
    {
        ArgumentNullException.ThrowIfNull(pilot);
        ArgumentNullException.ThrowIfNull(options);
        options.ThrowIfInvalid();
        Vda5050Json.Prepare(); // the first order must not wait for the schema evaluator to compile
        _pilot = pilot;
        Options = options;
        _book = new OrderBook(options.Capabilities.Height is null ? options.Capabilities with { Height = Units.ToMetres(options.Height) } : options.Capabilities);
        _actions = new OrderActionRunner(options.LoadHandlingTime);
        DriveClock clock = pilot.Clock;
        _wake = clock.CreateSignal();
        _stopMonitor = clock.CreateSignal();
        _workerExited = clock.CreateSignal();
        _monitorExited = clock.CreateSignal();
        clock.StartThread($"{options.SerialNumber}.Vda5050", WorkerMain);
        clock.StartThread($"{options.SerialNumber}.Vda5050.monitor", MonitorMain);
    }

    /// <summary>Raised after every event that changes the state (§6.10), with a snapshot of it (header not stamped).</summary>
    public event EventHandler<StateChangedEventArgs>? StateChanged;

    /// <summary>
    /// Raised for a <c>factsheetRequest</c> instant action, on the thread that handed the action in,
    /// after the state is updated: the transport publishes <see cref="GetFactsheet"/>. Without a
    /// handler the action is FAILED (there is nobody to send the factsheet).
    /// </summary>
    public event EventHandler? FactsheetRequested;

    /// <summary>The vehicle's parameters.</summary>
    public Vda5050VehicleOptions Options { get; }

    /// <summary>How many times a <see cref="StateChanged"/> handler threw (the vehicle goes on).</summary>
    public long HandlerFailures => Interlocked.Read(ref _handlerFailures);

    /// <summary>The last exception a <see cref="StateChanged"/> handler threw, or null.</summary>
    public Exception? LastHandlerFailure => Volatile.Read(ref _lastHandlerFailure);

    /// <summary>The pilot it drives.</summary>
    public PilotBase Pilot => _pilot;

    /// <summary>A snapshot of the state now (header fields left empty for the publisher to stamp).</summary>
    /// <returns>A new state message.</returns>
    public State GetState()
    {
        lock (_lock)
        {
            return BuildState();
        }
    }

    /// <summary>The instant actions this vehicle performs.</summary>
    public static IReadOnlyList<string> InstantActionTypes { get; } = ["startPause", "stopPause", "cancelOrder", "stateRequest", "factsheetRequest"];

    /// <summary>
    /// The factsheet (§6.15) of this vehicle: a three-wheel carrier that drives straight lines
    /// between node positions at up to <see cref="Vda5050VehicleOptions.Speed"/>, with the instant
    /// actions it performs and the node and edge actions of its capabilities (header not stamped).
    /// </summary>
    /// <returns>A new factsheet message.</returns>
    public Factsheet GetFactsheet()
    {
        var line = new SteeringLineFollowing();
        // One entry per actionType (§6.15.1: "Unique actionType"), with every scope it has.
        VehicleCapabilities caps = Options.Capabilities;
        var actions = InstantActionTypes.Select(t => (Type: t, Scope: "INSTANT"))
            .Concat(caps.NodeActionTypes.Order(StringComparer.Ordinal).Select(t => (Type: t, Scope: "NODE")))
            .Concat(caps.EdgeActionTypes.Order(StringComparer.Ordinal).Select(t => (Type: t, Scope: "EDGE")))
            .GroupBy(x => x.Type, StringComparer.Ordinal)
            .Select(g => Described(new AgvActionFeature { ActionType = g.Key, ActionScopes = g.Select(x => x.Scope).ToList() }))
            .ToList();
        return new Factsheet
        {
            TypeSpecification = new TypeSpecification
            {
                SeriesName = "Clumsy",
                SeriesDescription = "A Clumsy vehicle: edges between node positions, straight (forwards or backwards) or along their NURBS trajectory; no turning on the spot.",
                AgvKinematic = "THREEWHEEL",
                AgvClass = "CARRIER",
                MaxLoadMass = 0,
                LocalizationTypes = ["NATURAL"],
                NavigationTypes = ["VIRTUAL_LINE_GUIDED"],
            },
            PhysicalParameters = new PhysicalParameters
            {
                SpeedMin = Units.ToMetres(line.creepSpeed),
                SpeedMax = Units.ToMetres(Options.Speed),
                AccelerationMax = Units.ToMetres(line.acceleration),
                DecelerationMax = Units.ToMetres(line.deceleration),
                HeightMin = Units.ToMetres(Options.Height), // no lift: always this high
                HeightMax = Units.ToMetres(Options.Height),
                Width = Units.ToMetres(Options.Width),
                Length = Units.ToMetres(Options.Length),
            },
            ProtocolLimits = new ProtocolLimits { Timing = new Timing { MinOrderInterval = 0, MinStateInterval = Options.MonitorInterval.TotalSeconds } },
            ProtocolFeatures = new ProtocolFeatures { OptionalParameters = OptionalParameters(caps), AgvActions = actions },
        };
    }

    /// <summary>
    /// The optional fields of an order this vehicle reads (§6.15.1: "Optional parameters, that are not
    /// listed here, are assumed to be not supported by the AGV"): it needs every node's position. An edge's
    /// <c>length</c> and <c>corridor</c> it takes (it measures its own way and never leaves its path);
    /// <c>minHeight</c>, <c>direction</c>, <c>rotationAllowed</c> and <c>maxRotationSpeed</c> are not listed,
    /// and an order that sets them is refused (<see cref="VehicleCapabilities.Check"/>).
    /// </summary>
    private static List<OptionalParameter> OptionalParameters(VehicleCapabilities caps)
    {
        var list = new List<OptionalParameter> { new() { Parameter = "order.nodes.nodePosition", Support = "REQUIRED" } };
        string[] supported =
        [
            "order.nodes.nodePosition.theta", "order.nodes.nodePosition.allowedDeviationXY", "order.nodes.nodePosition.allowedDeviationTheta",
            "order.edges.maxSpeed", "order.edges.maxHeight", "order.edges.orientation", "order.edges.orientationType", "order.edges.trajectory",
            "order.edges.length", "order.edges.corridor",
        ];
        list.AddRange(supported.Select(p => new OptionalParameter { Parameter = p, Support = "SUPPORTED" }));
        if (caps.ZoneSetId is not null)
        {
            list.Add(new OptionalParameter { Parameter = "order.zoneSetId", Support = "SUPPORTED" });
        }

        return list;
    }

    /// <summary>The factsheet's description and parameters of an action type this vehicle performs.</summary>
    private static AgvActionFeature Described(AgvActionFeature f)
    {
        static ActionParameterFactsheet P(string key, string type, string text, bool optional) => new() { Key = key, ValueDataType = type, Description = text, IsOptional = optional };
        (f.ActionDescription, f.ActionParameters) = f.ActionType switch
        {
            "wait" => ("Stands (SOFT, HARD) or drives on (NONE) for the given time.", (IList<ActionParameterFactsheet>?)[P("duration", "NUMBER", "seconds, positive", false)]),
            "pick" => ("Picks a load (simulated: takes the load handling time), which then appears in the state's loads.", [P("loadId", "STRING", "the load's id", true), P("loadType", "STRING", "the load's type", true), P("lhd", "STRING", "the load handling device, reported as the load's position", true)]),
            "drop" => ("Drops a load (simulated: takes the load handling time); FAILED without one.", [P("loadId", "STRING", "the load to drop; default the last one picked", true)]),
            "startPause" => ("Stops the vehicle where it is and pauses its actions; FINISHED once it stands, with paused true.", null),
            "stopPause" => ("Ends the pause: the vehicle drives on and its paused actions resume.", null),
            "cancelOrder" => ("Stops the vehicle where it is and fails every action of the order not yet ended; FINISHED once it stands.", null),
            "stateRequest" => ("Sends the state now.", null),
            "factsheetRequest" => ("Sends the factsheet now.", null),
            _ => ((string?)null, (IList<ActionParameterFactsheet>?)null),
        };
        return f;
    }

    /// <summary>Handles a received <c>order</c> payload: schema check, then <see cref="ReceiveOrder(Order)"/>.</summary>
    /// <param name="utf8Json">The payload.</param>
    /// <returns>The decision; a malformed payload is <see cref="OrderOutcome.Rejected"/> with its validationError.</returns>
    public OrderDecision ReceiveOrder(ReadOnlySpan<byte> utf8Json)
    {
        ParseResult<Order> parsed = Vda5050Json.ParseOrder(utf8Json);

        if (parsed.Message is null)
        {
            ReportMalformed(parsed.Error!);
            return new OrderDecision(OrderOutcome.Rejected, [parsed.Error!]);
        }

        return ReceiveOrder(parsed.Message);
    }

    /// <summary>Handles a received order (§6.6): accepted, updated, ignored or rejected as <see cref="OrderBook"/> decides; errors go into the state.</summary>
    /// <param name="order">The order; the vehicle keeps it, do not change it afterwards.</param>
    /// <returns>The decision.</returns>
    public OrderDecision ReceiveOrder(Order order)
    {
        ArgumentNullException.ThrowIfNull(order);
        OrderDecision d;
        lock (_lock)
        {
            ObjectDisposedException.ThrowIf(_disposed, this);
            HashSet<string> horizonActions = OrderActionRunner.InSequence(_book.Nodes.Where(n => !n.Released), _book.Edges.Where(e => !e.Released))
                .Select(a => a.ActionId).ToHashSet(StringComparer.Ordinal);
            d = _book.Receive(order, CurrentPose(), _actionStates.Any(a => a.ActionStatus is not (ActionStatus.Finished or ActionStatus.Failed)));
            switch (d.Outcome)
            {
                case OrderOutcome.Accepted:
                    _generation++;
                    _warnings.Clear();
                    _actionStates.RemoveAll(a => a.ActionStatus is ActionStatus.Finished or ActionStatus.Failed);
                    _actions.Announce(OrderActionRunner.InSequence(order.Nodes, order.Edges), _actionStates);
                    _actions.Trigger(order.Nodes[0].Actions); // reached on acceptance
                    _distanceSinceLastNode = 0;
                    _newBaseRequest = NewBaseRequestLocked();
                    _wake.Set();
                    break;
                case OrderOutcome.Updated:
                    _warnings.Clear();
                    _actions.Forget(horizonActions, _actionStates); // the old horizon is gone
                    _actions.Announce(OrderActionRunner.InSequence(order.Nodes.Skip(1), order.Edges), _actionStates); // the stitching node keeps its first actions
                    _newBaseRequest = NewBaseRequestLocked(); // more base released: no longer asked for
                    _wake.Set();
                    break;
                case OrderOutcome.Rejected:
                    foreach (Vda5050Error e in d.Errors)
                    {
                        AddWarning(e);
                    }

                    break;
            }
        }

        Raise();
        return d;
    }

    /// <summary>Handles a received <c>instantActions</c> payload (under <c>actions</c> or the older <c>instantActions</c> key).</summary>
    /// <param name="utf8Json">The payload.</param>
    public void ReceiveInstantActions(ReadOnlySpan<byte> utf8Json)
    {
        ParseResult<InstantActions> parsed = Vda5050Json.ParseInstantActions(utf8Json);
        if (parsed.Message is null)
        {
            ReportMalformed(parsed.Error!);
            return;
        }

        ReceiveInstantActions(parsed.Message);
    }

    /// <summary>Performs instant actions (§6.9), in the order given.</summary>
    /// <param name="message">The message.</param>
    public void ReceiveInstantActions(InstantActions message)
    {
        ArgumentNullException.ThrowIfNull(message);
        DriveTask? toStop = null;
        bool factsheetWanted = false;
        lock (_lock)
        {
            ObjectDisposedException.ThrowIf(_disposed, this);
            foreach (VdaAction a in message.Actions)
            {
                var state = new ActionState { ActionId = a.ActionId, ActionType = a.ActionType, ActionDescription = a.ActionDescription, ActionStatus = ActionStatus.Running };
                _actionStates.RemoveAll(s => s.ActionId == a.ActionId);
                _actionStates.Add(state);
                switch (a.ActionType)
                {
                    case "startPause":
                        _pauseRequested = true;
                        _actions.Pause(_pilot.Clock.Timestamp); // §6.8.2: "All actions will be paused"
                        toStop ??= StopTaskLocked();
                        FinishWhenStanding(state);
                        break;
                    case "stopPause":
                        _pauseRequested = false;
                        _paused = false;
                        _actions.Resume(_pilot.Clock.Timestamp); // §6.8.2: "All paused actions will be resumed"
                        foreach (ActionState pending in _untilStandstill.Where(s => s.ActionType == "startPause").ToList())
                        {
                            pending.ActionStatus = ActionStatus.Failed;
                            pending.ResultDescription = "stopPause arrived before the vehicle stood still";
                            _untilStandstill.Remove(pending);
                        }

                        state.ActionStatus = ActionStatus.Finished;
                        _wake.Set();
                        break;
                    case "cancelOrder":
                        if (!(_book.IsActive(false) || _actions.Busy) || _book.Cancelled)
                        {
                            state.ActionStatus = ActionStatus.Failed;
                            state.ResultDescription = "there is no order to cancel";
                            AddWarning(new Vda5050Error
                            {
                                ErrorType = ErrorTypes.NoOrderToCancel,
                                ErrorLevel = ErrorLevel.Warning,
                                ErrorDescription = "cancelOrder received, but the vehicle has no order (or it was cancelled already).",
                                ErrorReferences = [.. HeaderRefs(message), new Reference("actionId", a.ActionId)],
                            });
                            break;
                        }

                        _book.Cancel();
                        _actions.CancelAll();
                        _generation++;
                        toStop ??= StopTaskLocked();
                        FinishWhenStanding(state);
                        break;
                    case "stateRequest":
                        state.ActionStatus = ActionStatus.Finished; // the state raised below is the one asked for
                        break;
                    case "factsheetRequest":
                        if (FactsheetRequested is null)
                        {
                            state.ActionStatus = ActionStatus.Failed;
                            state.ResultDescription = "no transport is attached to send the factsheet";
                        }
                        else
                        {
                            state.ActionStatus = ActionStatus.Finished; // handed to the transport below
                            factsheetWanted = true;
                        }

                        break;
                    default:
                        state.ActionStatus = ActionStatus.Failed;
                        state.ResultDescription = $"this vehicle does not perform the instant action {a.ActionType}";
                        AddWarning(new Vda5050Error
                        {
                            ErrorType = ErrorTypes.InstantActionError,
                            ErrorLevel = ErrorLevel.Warning,
                            ErrorDescription = $"Instant action {a.ActionId} of type {a.ActionType} is not supported by this vehicle.",
                            ErrorReferences = [.. HeaderRefs(message), new Reference("actionId", a.ActionId), new Reference("actionType", a.ActionType)],
                        });
                        break;
                }
            }
        }

        toStop?.Stop();
        Raise();
        if (factsheetWanted)
        {
            FactsheetRequested?.Invoke(this, EventArgs.Empty);
        }
    }

    /// <summary>
    /// A person at the vehicle acknowledges a safety stop: the FATAL errors are cleared and the
    /// vehicle drives on with the order it holds (the interrupted edge from where it stands).
    /// </summary>
    public void ResetSafetyStop()
    {
        lock (_lock)
        {
            _fatal.Clear();
            _halted = false;
            _wake.Set();
        }

        Raise();
    }

    /// <summary>Stops the vehicle (the running DriveTask, through the engine's stop path) and ends its threads.</summary>
    public void Dispose()
    {
        DriveTask? toStop;
        lock (_lock)
        {
            if (_disposed)
            {
                return;
            }

            _disposed = true;
            toStop = StopTaskLocked();
            _wake.Set();
            _stopMonitor.Set();
        }

        toStop?.Stop();
        _pilot.Clock.Wait(_workerExited);
        _pilot.Clock.Wait(_monitorExited);
    }

    private void WorkerMain()
    {
        try
        {
            while (true)
            {
                EdgePlan? plan;
                long? actionEnd;
                bool changed;
                lock (_lock)
                {
                    if (_disposed)
                    {
                        return;
                    }

                    _wake.Reset();
                    changed = StepActionsLocked();
                    plan = _actions.BlocksDriving ? null : NextPlanLocked(); // SOFT and HARD actions hold the vehicle (§6.12)
                    if (plan is not null && _moving && _actions.WouldHold(plan.Edge.Actions))
                    {
                        // SOFT and HARD edge actions run with the vehicle standing (§6.12: "Vehicle must not
                        // drive"): it first comes to rest at the start node (the monitor wakes us then).
                        plan = null;
                    }
                    else if (plan is not null && _actions.Trigger(plan.Edge.Actions))
                    {
                        // The vehicle enters the edge as it starts to drive it (§6.10.2: not while it must
                        // still stand at the start node): its actions are triggered now. SOFT and HARD ones
                        // hold it at the start of the edge until they end; NONE ones run while it drives.
                        changed = true;
                        StepActionsLocked();
                        if (_actions.BlocksDriving)
                        {
                            plan = null;
                        }
                    }

                    actionEnd = _actions.NextEnd;
                }

                if (changed)
                {
                    Raise();
                }

                if (plan is null)
                {
                    _pilot.Clock.WaitUntil(actionEnd ?? long.MaxValue, _wake);
                    continue;
                }

                Drive(plan);
            }
        }
        finally
        {
            _workerExited.Set();
        }
    }

    /// <summary>The next edge to drive, or null: nothing released, paused, halted, or disposed. Under the lock.</summary>
    private EdgePlan? NextPlanLocked()
    {
        if (_pauseRequested || _halted || _disposed || _book.NextReleasedEdge is not { } next)
        {
            return null;
        }

        NodePosition from = next.From.NodePosition!;
        NodePosition to = next.To.NodePosition!;

        // A trajectory was checked when the order was taken (VehicleCapabilities): only tangential orientations.
        AgvPath? path = next.Edge.Trajectory is { } trajectory ? EdgeTrajectory.ToPath(trajectory) : null;
        bool reverse = VehicleCapabilities.DrivesReversed(next.Edge, path is null ? EdgeGeometry.Of(from, to).Direction : 0) ?? false;
        double speed = Math.Min(Options.Speed, next.Edge.MaxSpeed is double max ? Units.ToMillimetres(max) : double.PositiveInfinity);
        return new EdgePlan(next.Edge, next.To, Units.ToMillimetres(from.X), Units.ToMillimetres(from.Y), Units.ToMillimetres(to.X), Units.ToMillimetres(to.Y), reverse ? -speed : speed, _generation, path);
    }

    private void Drive(EdgePlan plan)
    {
        IEnumerable<bool> movement;
        try
        {
            // An edge with a trajectory follows it (it is resumed from wherever the vehicle stands after
            // an obstacle stop: the movement projects the pose onto the path); a straight edge is a line.
            movement = plan.Path is { } path
                ? new SteeringPathFollowing { Pilot = _pilot, path = path, basespeed = plan.Speed }.Follow()
                : new SteeringLineFollowing
                {
                    Pilot = _pilot,
                    srcX = plan.SrcX,
                    srcY = plan.SrcY,
                    dstX = plan.DstX,
                    dstY = plan.DstY,
                    basespeed = plan.Speed,
                }.Follow();
        }
        catch (Exception e)
        {
            lock (_lock)
            {
                Fatal(ErrorTypes.SafetyStop, plan, $"Edge {plan.Edge.EdgeId} could not be started: {e.Message}");
            }

            Raise();
            return;
        }

        (StopReason reason, string detail, bool ours) = RunTask(movement, $"{Options.SerialNumber} {plan.Edge.EdgeId}", plan, clearance: false);
        bool clear = false;
        lock (_lock)
        {
            if (plan.Generation != _generation)
            {
                // The order was cancelled or replaced while this edge was driven: its outcome no longer counts.
            }
            else if (reason == StopReason.Completed)
            {
                VehiclePose pose = CurrentPose();
                if (Options.Capabilities.IsWithin(plan.To.NodePosition!, pose))
                {
                    // §6.10.2: traversing the node leaves the edge (its actions that still run are finished)
                    // and triggers the node's actions.
                    Node reached = _book.TraverseNext();
                    LeaveEdgeLocked(plan.Edge);
                    _actions.Trigger(reached.Actions);
                    _distanceSinceLastNode = 0;
                    StepActionsLocked();
                }
                else
                {
                    Fatal(ErrorTypes.NodeNotReached, plan, string.Create(CultureInfo.InvariantCulture, $"Edge {plan.Edge.EdgeId} ended with the vehicle at ({pose.X:0.###}, {pose.Y:0.###}) m, {pose.Theta:0.###} rad, outside the deviation of node {plan.To.NodeId}."));
                }
            }
            else if (reason == StopReason.ConditionFired)
            {
                // The protective field: a WARNING while it lasts (§6.10.5), and the edge is driven on once the way is clear.
                _fieldViolation = new Vda5050Error
                {
                    ErrorType = ErrorTypes.FieldViolation,
                    ErrorLevel = ErrorLevel.Warning,
                    ErrorDescription = $"Obstacle in the protective field on edge {plan.Edge.EdgeId}: {detail}; the vehicle waits until the way is clear.",
                    ErrorReferences = [new("orderId", _book.OrderId), new("edgeId", plan.Edge.EdgeId)],
                };
                clear = true;
            }
            else if (!(reason == StopReason.StopRequested && ours))
            {
                Fatal(ErrorTypes.SafetyStop, plan, $"The DriveTask of edge {plan.Edge.EdgeId} was stopped ({reason}): {detail}");
            }
        }

        Raise();
        if (!clear)
        {
            return;
        }

        IEnumerable<bool> wait = new WaitForClearance { Pilot = _pilot, distClear = Options.ClearDistance, holdTime = Options.ClearHoldTime.TotalMilliseconds }.Get();
        (StopReason waited, string why, bool ourStop) = RunTask(wait, $"{Options.SerialNumber} {plan.Edge.EdgeId} clearance", plan, clearance: true);
        lock (_lock)
        {
            _fieldViolation = null;
            if (plan.Generation == _generation && waited != StopReason.Completed && !(waited == StopReason.StopRequested && ourStop))
            {
                Fatal(ErrorTypes.SafetyStop, plan, $"Waiting for a clear way on edge {plan.Edge.EdgeId} was stopped ({waited}): {why}");
            }
        }

        Raise();
    }

    /// <summary>
    /// Runs one DriveTask on the pilot (an edge, with the protective field unless switched off, or
    /// the wait for a clear way) and waits for it without holding the lock. A pause, cancel or
    /// dispose that came in meanwhile stops it at once.
    /// </summary>
    private (StopReason Reason, string Detail, bool Ours) RunTask(IEnumerable<bool> movement, string name, EdgePlan plan, bool clearance)
    {
        DriveTask task;
        ProtectiveFieldCheck? field = null;
        try
        {
            task = DriveTask.WaitDriveTaskBegin(movement, new DriveTaskOptions { Name = name, Scheduler = Options.Scheduler });
            if (!clearance && Options.ProtectiveField)
            {
                field = new ProtectiveFieldCheck { Pilot = _pilot };
                task.DoUntil(field.Get());
            }
        }
        catch (Exception e)
        {
            return (StopReason.Faulted, $"{e.GetType().Name}: {e.Message}", false);
        }

        bool stopNow;
        lock (_lock)
        {
            _task = task;
            _clearing = clearance;
            stopNow = _pauseRequested || _disposed || plan.Generation != _generation;
            _stopRequestedByUs = stopNow;
        }

        if (stopNow)
        {
            task.Stop();
        }

        Raise();
        StopReason reason;
        string detail = "";
        try
        {
            task.Wait();
            reason = task.StopReason;
            detail = field?.LastCause ?? "";
        }
        catch (DriveStoppedException e)
        {
            reason = e.Reason;
            detail = e.Message;
        }
        catch (Exception e)
        {
            reason = StopReason.Faulted;
            detail = $"{e.GetType().Name}: {e.Message}";
        }

        lock (_lock)
        {
            bool ours = _stopRequestedByUs;
            _task = null;
            _clearing = false;
            _stopRequestedByUs = false;
            return (reason, detail, ours);
        }
    }

    private void MonitorMain()
    {
        try
        {
            DriveClock clock = _pilot.Clock;
            long interval = DriveClock.ToNanoseconds(Options.MonitorInterval);
            long braking = Math.Min(interval, DriveClock.ToNanoseconds(Options.BrakingMonitorInterval));
            long step = interval;
            // Speed and standstill from the odometry when the pilot has one: differentiating the localised
            // pose would turn its noise and jumps into motion (a vehicle at rest "driving" at 20 mm/s).
            Pose Measure() => _pilot.TryReadOdometry(out Pose odometry) ? odometry : _pilot.ReadPose();
            Pose last = Measure();
            long next = clock.Timestamp;
            while (!clock.WaitUntil(next += step, _stopMonitor))
            {
                Pose p = Measure();
                double dt = (p.Timestamp - last.Timestamp) / 1e9;
                if (!(dt > 0) || !p.IsFinite || !last.IsFinite)
                {
                    last = p;
                    continue;
                }

                double dx = p.X - last.X;
                double dy = p.Y - last.Y;
                double c = Math.Cos(p.Heading);
                double s = Math.Sin(p.Heading);
                double vx = ((dx * c) + (dy * s)) / dt;
                double vy = ((-dx * s) + (dy * c)) / dt;
                double omega = Units.AngleDifference(p.Heading, last.Heading) / dt;
                last = p;
                bool changed;
                lock (_lock)
                {
                    _distanceSinceLastNode += Math.Sqrt((dx * dx) + (dy * dy));
                    bool request = NewBaseRequestLocked();
                    changed = request != _newBaseRequest;
                    _newBaseRequest = request;
                    _velocity = new Velocity { Vx = Units.ToMetres(vx), Vy = Units.ToMetres(vy), Omega = omega };
                    bool moving = Math.Sqrt((vx * vx) + (vy * vy)) > Options.StandstillSpeed || Math.Abs(omega) > Options.StandstillTurnRate;
                    bool wasDriving = DrivingLocked;
                    if (_moving && !moving)
                    {
                        _wake.Set(); // the worker may wait for the vehicle to stand before it enters an edge
                    }

                    _moving = moving;
                    changed |= wasDriving != DrivingLocked;
                    changed |= CompleteStandstillActionsLocked();
                    changed |= StepActionsLocked(); // NONE actions end while the vehicle drives

                    // Braking with nothing driving it (paused, cancelled, stopped): sample faster, so the
                    // standstill that ends startPause or cancelOrder is seen within a few ms, not 50.
                    step = moving && (_task is null || _untilStandstill.Count > 0) ? braking : interval;
                }

                if (changed)
                {
                    Raise();
                }
            }
        }
        finally
        {
            _monitorExited.Set();
        }
    }

    /// <summary>
    /// Whether to ask for a new base: driving an order with an unreleased horizon, with at most
    /// <see cref="Vda5050VehicleOptions.NewBaseRequestDistance"/> of released base left, measured
    /// straight from the vehicle to the next node and from node to node. Under the lock.
    /// </summary>
    private bool NewBaseRequestLocked()
    {
        IReadOnlyList<Node> nodes = _book.Nodes;
        if (Options.NewBaseRequestDistance <= 0 || nodes.Count == 0 || !nodes[0].Released || nodes[^1].Released)
        {
            return false; // no base left to drive, or no horizon to release
        }

        Pose p = _pilot.ReadPose();
        double left = 0;
        double x = p.X;
        double y = p.Y;
        foreach (Node n in nodes)
        {
            if (!n.Released || n.NodePosition is not { } np)
            {
                break;
            }

            double nx = Units.ToMillimetres(np.X);
            double ny = Units.ToMillimetres(np.Y);
            left += Math.Sqrt(((nx - x) * (nx - x)) + ((ny - y) * (ny - y)));
            (x, y) = (nx, ny);
        }

        return left <= Options.NewBaseRequestDistance;
    }

    /// <summary>Ends the node and edge actions that are due and starts those that may start. Under the lock.</summary>
    private bool StepActionsLocked()
    {
        var errors = new List<Vda5050Error>();
        bool changed = _actions.Step(_pilot.Clock.Timestamp, errors);
        AddActionWarningsLocked(errors);

        if (changed)
        {
            _wake.Set(); // the worker re-plans: a blocking action may have ended
        }

        return changed;
    }

    /// <summary>The edge was left (§6.10.2): its actions that still run are finished. Under the lock.</summary>
    private void LeaveEdgeLocked(Edge edge)
    {
        var errors = new List<Vda5050Error>();
        _actions.LeaveEdge(edge, errors);
        AddActionWarningsLocked(errors);
    }

    /// <summary>Reports the warnings of failed actions, with the order they belong to. Under the lock.</summary>
    private void AddActionWarningsLocked(List<Vda5050Error> errors)
    {
        foreach (Vda5050Error e in errors)
        {
            e.ErrorReferences.Insert(0, new Reference("orderId", _book.OrderId));
            AddWarning(e);
        }
    }

    /// <summary>Whether the vehicle drives: a DriveTask runs, or the pose still moves (braking).</summary>
    private bool DrivingLocked => (_task is not null && !_clearing) || _moving;

    /// <summary>Finishes startPause/cancelOrder actions once the vehicle stands. Under the lock.</summary>
    private bool CompleteStandstillActionsLocked()
    {
        if (DrivingLocked || _untilStandstill.Count == 0)
        {
            return false;
        }

        foreach (ActionState a in _untilStandstill)
        {
            a.ActionStatus = ActionStatus.Finished;
            if (a.ActionType == "startPause")
            {
                _paused = true;
            }
        }

        _untilStandstill.Clear();
        return true;
    }

    private void FinishWhenStanding(ActionState state)
    {
        _untilStandstill.Add(state);
        CompleteStandstillActionsLocked();
    }

    /// <summary>Asks the running DriveTask to stop (the caller stops it after leaving the lock). Under the lock.</summary>
    private DriveTask? StopTaskLocked()
    {
        if (_task is null)
        {
            return null;
        }

        _stopRequestedByUs = true;
        return _task;
    }

    /// <summary>Records a FATAL error and halts the vehicle. Under the lock.</summary>
    private void Fatal(string type, EdgePlan plan, string description)
    {
        _halted = true;
        _fatal.Add(new Vda5050Error
        {
            ErrorType = type,
            ErrorLevel = ErrorLevel.Fatal,
            ErrorDescription = description,
            ErrorHint = "The vehicle stays where it is. Check it, then acknowledge at the vehicle (ResetSafetyStop); cancelling the order does not clear this error.",
            ErrorReferences =
            [
                new("orderId", _book.OrderId),
                new("orderUpdateId", _book.OrderUpdateId.ToString(CultureInfo.InvariantCulture)),
                new("edgeId", plan.Edge.EdgeId),
                new("nodeId", plan.To.NodeId),
            ],
        });
    }

    /// <summary>A malformed message (§6.6.4.1): its validationError goes into the state, which is raised.</summary>
    private void ReportMalformed(Vda5050Error e)
    {
        lock (_lock)
        {
            AddWarning(e);
        }

        Raise();
    }

    private void AddWarning(Vda5050Error e)
    {
        _warnings.Add(e);
        if (_warnings.Count > MaxWarnings)
        {
            _warnings.RemoveAt(0);
        }
    }

    private static List<Reference> HeaderRefs(InstantActions m) =>
        [new("headerId", m.HeaderId.ToString(CultureInfo.InvariantCulture)), new("topic", Vda5050Json.InstantActionsTopic)];

    /// <summary>The pose in protocol units on the vehicle's map. Reads the pilot.</summary>
    private VehiclePose CurrentPose()
    {
        Pose p = _pilot.ReadPose();
        return new VehiclePose(Units.ToMetres(p.X), Units.ToMetres(p.Y), Units.NormalizeAngle(p.Heading), Options.Capabilities.MapId);
    }

    private State BuildState()
    {
        Pose p = _pilot.ReadPose();
        return new State
        {
            OrderId = _book.OrderId,
            OrderUpdateId = _book.OrderUpdateId,
            Maps = [new AgvMap { MapId = Options.Capabilities.MapId, MapVersion = Options.Capabilities.MapVersion, MapStatus = "ENABLED" }],
            ZoneSetId = Options.Capabilities.ZoneSetId,
            LastNodeId = _book.LastNodeId,
            LastNodeSequenceId = _book.LastNodeSequenceId,
            NodeStates = _book.Nodes.Select(n => new NodeState
            {
                NodeId = n.NodeId,
                SequenceId = n.SequenceId,
                NodeDescription = n.NodeDescription,
                Released = n.Released,
                NodePosition = n.NodePosition is { } np ? new NodeStatePosition { X = np.X, Y = np.Y, Theta = np.Theta, MapId = np.MapId } : null,
            }).ToList(),
            EdgeStates = _book.Edges.Select(e => new EdgeState { EdgeId = e.EdgeId, SequenceId = e.SequenceId, EdgeDescription = e.EdgeDescription, Released = e.Released, Trajectory = EdgeTrajectory.Copy(e.Trajectory) }).ToList(),
            Driving = DrivingLocked,
            Paused = _paused,
            NewBaseRequest = _newBaseRequest,
            DistanceSinceLastNode = Units.ToMetres(_distanceSinceLastNode),
            AgvPosition = p.IsFinite
                ? new AgvPosition { X = Units.ToMetres(p.X), Y = Units.ToMetres(p.Y), Theta = Units.NormalizeAngle(p.Heading), MapId = Options.Capabilities.MapId, PositionInitialized = true }
                : new AgvPosition { MapId = Options.Capabilities.MapId, PositionInitialized = false },
            Velocity = new Velocity { Vx = _velocity.Vx, Vy = _velocity.Vy, Omega = _velocity.Omega },
            Loads = _actions.Loads.Select(l => new Load { LoadId = l.LoadId, LoadType = l.LoadType, LoadPosition = l.LoadPosition, Weight = l.Weight }).ToList(),
            ActionStates = _actionStates.Select(a => new ActionState { ActionId = a.ActionId, ActionType = a.ActionType, ActionDescription = a.ActionDescription, ActionStatus = a.ActionStatus, ResultDescription = a.ResultDescription }).ToList(),
            BatteryState = Options.Battery(),
            OperatingMode = Options.OperatingMode,
            Errors = [.. _fatal.Select(Copy), .. (_fieldViolation is null ? [] : new[] { Copy(_fieldViolation) }), .. _warnings.Select(Copy)],
            // §6.10.6 eStop: AUTOACK while the protective field holds the vehicle (it drives on by itself once the
            // way is clear), MANUAL while a safety stop holds it until a person resets it at the vehicle.
            SafetyState = new SafetyState { EStop = _halted ? EStop.Manual : _fieldViolation is not null ? EStop.AutoAck : EStop.None, FieldViolation = _fieldViolation is not null },
        };
    }

    private static Vda5050Error Copy(Vda5050Error e) => new()
    {
        ErrorType = e.ErrorType,
        ErrorLevel = e.ErrorLevel,
        ErrorDescription = e.ErrorDescription,
        ErrorHint = e.ErrorHint,
        ErrorReferences = e.ErrorReferences.Select(r => new Reference(r.ReferenceKey, r.ReferenceValue)).ToList(),
    };

    /// <summary>Raises <see cref="StateChanged"/> with a fresh snapshot; handlers one at a time, in order.</summary>
    private void Raise()
    {
        lock (_raiseLock)
        {
            State snapshot;
            lock (_lock)
            {
                snapshot = BuildState();
            }

            try
            {
                StateChanged?.Invoke(this, new StateChangedEventArgs(snapshot));
            }
#pragma warning disable CA1031 // a handler's failure must not end the vehicle's worker or monitor thread
            catch (Exception e)
#pragma warning restore CA1031
            {
                Interlocked.Increment(ref _handlerFailures);
                Volatile.Write(ref _lastHandlerFailure, e);
            }
        }
    }

    /// <summary>One edge to drive, in Clumsy units.</summary>
    private sealed record EdgePlan(Edge Edge, Node To, double SrcX, double SrcY, double DstX, double DstY, double Speed, long Generation, AgvPath? Path);
}
